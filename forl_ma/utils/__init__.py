"""Small helpers shared across packages: atomic file output (:mod:`forl_ma.utils.io`) and
boundary checks (:mod:`forl_ma.utils.validation`)."""

from forl_ma.utils.io import (
    atomic_writer,
    json_default,
    write_bytes_atomic,
    write_csv_atomic,
    write_figure_atomic,
    write_json_atomic,
    write_text_atomic,
)

__all__ = [
    "atomic_writer",
    "json_default",
    "write_bytes_atomic",
    "write_csv_atomic",
    "write_figure_atomic",
    "write_json_atomic",
    "write_text_atomic",
]
