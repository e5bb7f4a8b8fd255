"""Initialise Warp once, without its module-load chatter (it would drown the progress bar)."""
import warp as wp


def init_warp() -> None:
    if hasattr(wp, "LOG_WARNING"):  # Warp >= 1.10: a log level replaces config.quiet
        wp.config.log_level = wp.LOG_WARNING
    else:  # pragma: no cover
        wp.config.quiet = True
    wp.init()
