"""Erasing a logger only when the PC holds its pages (docs/HOST.md "Verified erase").

Every page an ERASE would free must be in the dump for that logger id as a verified
copy that can no longer change (download.final_seqs): a page still being recorded, a
last page that grew since, a page recorded as damaged, or one never downloaded blocks
the erase, and the refusal names them. `force` erases anyway. The erase itself goes
through the firmware's guarded two-step ERASE_TOKEN / ERASE (PROTOCOL.md).
"""
import dataclasses
import typing

from .. import formats as f
from .download import final_seqs, seq_ranges
from ..store.dump import dump_path, read_dump
from ..errors import Exit, LedlError


class NotVerifiedError(LedlError):
    """Pages the erase would free are not verified on disk."""
    exit = Exit.ERASE_REFUSED


@dataclasses.dataclass
class EraseReport:
    logger_id: int
    dump_path: object
    through_seq: int
    would_erase: list  # seqs on the logger an erase through `through_seq` touches
    not_verified: list  # of those, the seqs the dump does not hold final and verified
    erased: int = 0  # pages the logger says it erased
    forced: bool = False


class ErasePlan(typing.NamedTuple):
    would_erase: list  # seqs an erase through `through_seq` would free
    not_verified: list  # of those, the seqs not verified (and final) on disk


def erase_plan(flights, dump, through_seq=f.ERASE_ALL):
    """What an erase through `through_seq` would free and what of it the PC lacks.

    The flight being recorded is never erased by the firmware, so it is left out."""
    would = [s for fl in flights if not fl.flags.recording
             for s in range(fl.first_seq, fl.last_seq + 1) if s <= through_seq]
    have = final_seqs(dump, flights)
    return ErasePlan(would_erase=would, not_verified=[s for s in would if s not in have])


def verified_erase(client, out_dir, force=False, through_seq=f.ERASE_ALL):
    """Erase the logger behind `client` if OUT_DIR holds every page it would free."""
    ident = client.hello()
    flights = list(client.list_flights())
    recording = [fl for fl in flights if fl.flags.recording]
    if recording and through_seq == f.ERASE_ALL:
        through_seq = recording[0].first_seq - 1  # all but the flight being recorded
    path = dump_path(out_dir, ident.logger_id)
    dump = read_dump(path) if path.exists() else None
    would, missing = erase_plan(flights, dump, through_seq)
    report = EraseReport(logger_id=ident.logger_id, dump_path=path, through_seq=through_seq,
                         would_erase=would, not_verified=missing, forced=force)
    if missing and not force:
        where = f"in {path}" if dump is not None else f"(no dump at {path})"
        raise NotVerifiedError(
            f"not erased: {len(missing)} of {len(would)} pages are not verified {where}: "
            f"seq {seq_ranges(missing)}; run ledl download first, or --force")
    if would or force:
        report.erased = client.erase(through_seq)
    return report
