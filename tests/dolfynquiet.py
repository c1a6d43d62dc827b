"""DOLfYN run without its warnings, log lines and prints: the tests' reference decodes."""

import contextlib
import io
import logging
import warnings
from collections.abc import Iterator


@contextlib.contextmanager
def dolfyn_quiet() -> Iterator[None]:
    """Within: warnings ignored, log records below ERROR dropped, stdout discarded."""
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        logging.disable(logging.WARNING)
        try:
            yield
        finally:
            logging.disable(logging.NOTSET)
