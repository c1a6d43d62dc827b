"""The lines of a default-layout CSV file, to count what a mutation leaves intact.

A data row is intact when its bytes, the newline before it and its own
newline survive (so it is neither damaged nor merged with a neighbour) and
the header line survives too.  Row times are parsed here from the ISO 8601
text with NumPy, not by cptlogs.
"""

from dataclasses import dataclass

import numpy as np

from fuzzkit.mutate import Mutation


@dataclass(frozen=True)
class CsvLayout:
    """The header's end and, per data row, its byte range and time (ns)."""

    header_end: int
    starts: np.ndarray
    ends: np.ndarray
    times_ns: np.ndarray

    def intact_times(self, mutation: Mutation) -> set[int]:
        """Times of the rows that survive ``mutation`` (none when the header is damaged)."""
        if not mutation.intact(0, self.header_end):
            return set()
        return {int(t) for s, e, t in zip(self.starts, self.ends, self.times_ns, strict=True)
                if mutation.intact(s - 1, e)}


def layout(data: bytes) -> CsvLayout:
    """Split an intact CSV file with an ISO 8601 ``time`` first column into rows."""
    newlines = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) == ord("\n"))
    starts, ends = newlines[:-1] + 1, newlines[1:] + 1
    text = data.decode("ascii").splitlines()[1:]
    stamps = np.array([line.split(",", 1)[0].rstrip("Z") for line in text],
                      dtype="datetime64[ns]")
    return CsvLayout(int(newlines[0]) + 1, starts, ends, stamps.astype(np.int64))
