"""Small helpers shared across packages (atomic file writes)."""

from forl_ma.utils.atomic import write_csv_atomic, write_json_atomic, write_text_atomic

__all__ = ["write_csv_atomic", "write_json_atomic", "write_text_atomic"]
