"""Start the service: check the configuration, then run the app on uvicorn until stopped."""

from __future__ import annotations

import uvicorn

from dmapf.service.app import create_app
from dmapf.service.config import ServiceConfig


def serve(config: ServiceConfig) -> None:
    """Serve ``config`` until SIGINT or SIGTERM; BadInput (before binding) on unsafe settings."""
    config.check()
    server = uvicorn.Server(
        uvicorn.Config(
            create_app(config),
            host=config.host,
            port=config.port,
            log_level="warning",
            # httptools' parser (the service extra) when installed, else h11; asyncio's own loop
            # (uvloop saves little here: the time goes to the solver, the pipe and the store)
            http="auto",
            loop="asyncio",
            timeout_graceful_shutdown=3,  # open event streams would hold a stop forever
        )
    )
    server.run()
