"""A Dask scheduler address checked and its scheduler asked who it is, within a bounded time,
before a ``Client`` is made — so that every bad address is bad input, reported quickly.

distributed's ``Client`` alone hung for good on a server that accepts the connection and
never answers (SIGTERM then printed "interrupted" and did not end the process), gave a raw
traceback for one that answers HTTP, took 12–13 s over a malformed address and ended in a
``Client.__del__`` traceback, and took ``""`` for "start a local cluster". Here the address
is parsed first (a scheme distributed serves, a host and a port), then one ``identity`` call
goes to it in an event loop of its own, cancelled at the deadline whatever it waits for.
"""
from __future__ import annotations

import asyncio
from typing import Any

from orchestrator.safety.errors import BadInput, named

# the schemes of a remote scheduler (distributed's inproc:// reaches only this process)
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
EXPECTED = "expected tcp://HOST:PORT, or tls://, ws://, wss://, ucx://"


def checked_address(address: str) -> str:
    """``address`` as distributed writes it (``HOST:PORT`` taken as ``tcp://HOST:PORT``);
    BadInput naming it unless it is a scheme of ``SCHEMES``, a host and a port 1–65535."""
    from distributed.comm.addressing import parse_host_port, unparse_address

    where = f"--scheduler {named(repr(address))}"
    text = address.strip()
    scheme, sep, location = text.partition("://")
    if not sep:
        scheme, location = "tcp", text
    if scheme not in SCHEMES:
        raise BadInput(f"{where}: not a Dask scheduler address ({EXPECTED}; 'none' runs "
                       "the points in this process)")
    try:
        host, port = parse_host_port(location)
    except (ValueError, TypeError):
        host, port = "", None
    if not host or not isinstance(port, int) or not 0 < port < 2 ** 16:
        raise BadInput(f"{where}: not a Dask scheduler address ({EXPECTED}; a port "
                       "1 to 65535)")
    return unparse_address(scheme, location)


def identity(address: str, timeout: float) -> dict[str, Any]:
    """The scheduler's answer to ``identity`` (its type, workers, …): connected within
    ``timeout`` [s], answered within ``timeout`` more; BadInput naming the address when
    nothing answers in time, or something that is not a Dask scheduler does."""
    where = f"--scheduler {named(address)}"
    try:
        answer = asyncio.run(_ask(address, timeout))
    except _Silent:
        raise BadInput(f"{where}: no Dask scheduler answered within {timeout:g} s (what "
                       "accepts the connection there does not answer as one)") from None
    except (OSError, EOFError, TimeoutError) as exc:    # refused, reset, closed, no route
        raise BadInput(f"{where}: no Dask scheduler reachable within {timeout:g} s "
                       f"({named(str(exc))})") from None
    except Exception as exc:                    # an answer distributed cannot read
        raise BadInput(f"{where}: what answers there is not a Dask scheduler "
                       f"({type(exc).__name__}: {named(str(exc))})") from None
    if not (isinstance(answer, dict) and answer.get("type") == "Scheduler"):
        kind = answer.get("type") if isinstance(answer, dict) else type(answer).__name__
        raise BadInput(f"{where}: what answers there is not a Dask scheduler (a "
                       f"{named(str(kind))})")
    return answer


class _Silent(Exception):
    """Connected, but no answer came in time."""


async def _ask(address: str, timeout: float) -> Any:
    """The answer to ``identity``; each wait cancelled at its deadline (distributed's
    handshake after the connection has none of its own)."""
    from distributed.comm import connect
    from distributed.comm.addressing import parse_address, parse_host_port

    scheme, location = parse_address(address)
    if scheme == "tcp":                         # is anything listening? (refused: OSError)
        try:
            _, writer = await asyncio.wait_for(
                asyncio.open_connection(*parse_host_port(location)), timeout)
        except asyncio.TimeoutError:
            raise TimeoutError(f"no connection within {timeout:g} s") from None
        writer.close()
    try:                     # distributed's handshake: a silent server keeps it waiting
        comm = await asyncio.wait_for(connect(address, timeout=timeout), timeout)
    except asyncio.TimeoutError:
        if scheme == "tcp":
            raise _Silent from None
        raise TimeoutError(f"no connection within {timeout:g} s") from None
    try:
        await asyncio.wait_for(comm.write({"op": "identity", "reply": True}), timeout)
        return await asyncio.wait_for(comm.read(), timeout)
    except asyncio.TimeoutError:
        raise _Silent from None
    finally:
        comm.abort()
