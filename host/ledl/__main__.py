"""python -m ledl: the ledl command."""
from .cli import main

main()
