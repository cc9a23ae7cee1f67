"""Logging set-up of the daemon: plain lines, or JSON lines (one object a record, with the
record's structured `extra` fields such as `metrics`) for log collectors."""

from __future__ import annotations

import json
import logging
import sys

STRUCTURED_FIELDS = ("metrics", "watchdog", "source")


class JsonFormatter(logging.Formatter):
    """{"time", "level", "logger", "message"} plus any STRUCTURED_FIELDS the record carries."""

    def format(self, record: logging.LogRecord) -> str:
        line = {
            "time": record.created,
            "level": record.levelname,
            "logger": record.name,
            "message": record.getMessage(),
        }
        line.update({k: getattr(record, k) for k in STRUCTURED_FIELDS if hasattr(record, k)})
        if record.exc_info:
            line["exception"] = self.formatException(record.exc_info)
        return json.dumps(line, default=str)


def configure_logging(
    json_lines: bool, level: int = logging.INFO, quiet: tuple[str, ...] = ("rospy", "rosout")
) -> None:
    """Route the root logger to stderr, as JSON lines or as plain text; the `quiet` loggers
    (rospy's connection chatter) only from warnings up."""
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(
        JsonFormatter() if json_lines else logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s")
    )
    root = logging.getLogger()
    root.handlers[:] = [handler]
    root.setLevel(level)
    for name in quiet:
        logging.getLogger(name).setLevel(max(level, logging.WARNING))
