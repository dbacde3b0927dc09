"""Tokens never reach the access log: ``RedactTokens`` rewrites ``token=...`` in the request
line uvicorn logs (a token in the query string is accepted for websockets from browsers)."""

from __future__ import annotations

import logging
import re

TOKEN = re.compile(r"(?<=[?&]token=)[^&\s\"]*")
ACCESS_LOGGER = "uvicorn.access"


class RedactTokens(logging.Filter):
    """Replaces the value of every ``token`` query parameter in a log record's arguments."""

    def filter(self, record: logging.LogRecord) -> bool:
        if isinstance(record.args, tuple):
            record.args = tuple(
                TOKEN.sub("REDACTED", arg) if isinstance(arg, str) else arg for arg in record.args
            )
        record.msg = TOKEN.sub("REDACTED", str(record.msg))
        return True


def install() -> None:
    """Redact tokens from uvicorn's access log (once per process)."""
    logger = logging.getLogger(ACCESS_LOGGER)
    if not any(isinstance(f, RedactTokens) for f in logger.filters):
        logger.addFilter(RedactTokens())
