"""`ledl sim`: the simulator offered as a command of the host's `ledl` (entry point
`ledl.commands`), so the host never imports the simulator itself."""
import click


@click.command(context_settings=dict(ignore_unknown_options=True, allow_extra_args=True,
                                     help_option_names=[]))
@click.pass_context
def sim(ctx):
    """Run the simulated logger (see: ledl sim --help).

    Run the simulated logger (options are those of ledlsim.server; try: ledl sim --help).

    Example: ledl sim --baud 9600
    """
    from . import server  # imported late: `ledl --help` stays quick

    ctx.exit(server.main(list(ctx.args)) or 0)
