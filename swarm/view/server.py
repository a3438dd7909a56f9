"""`swarm view`: a local web page that shows a fleet live or plays a recorded run.

Starlette (ASGI) served by uvicorn; the page (static/index.html, a canvas and plain JavaScript,
no build step) asks `GET /api/scene` for the arena and then either
- live: opens the WebSocket `/ws`, which first sends what the feed holds (every robot's last
  status, the last events, the last truth) and then every record as it arrives, truth at most
  `max_fps` times a second per page (the latest one wins when the fleet runs faster);
- recording: fetches `GET /api/recording` (every truth, status and event record of the run) once
  and plays it in the page, with play, pause, seek and speed.
`GET /api/recognitions` gives each imitating robot's last recognition (the timeline `swarm
imitation` draws) from the run's knowledge checkpoints, for a run directory (recorded or
followed); a fleet seen only through the bus has none there. Messages are JSON objects
{"kind": "truth" | "status" | "event", "data": record}, the records in the run directory's
line format (feed.py).
"""

from __future__ import annotations

import asyncio
import contextlib
from pathlib import Path

from starlette.applications import Starlette
from starlette.responses import FileResponse, JSONResponse, Response
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect

from swarm.view.feed import LiveFeed, Recording, RunDirFeed

STATIC = Path(__file__).resolve().parent / "static"


class _Page:
    """One connected page: its queue of records; truths coalesce to the latest."""

    def __init__(self) -> None:
        self.queue: asyncio.Queue[tuple[str, dict]] = asyncio.Queue(maxsize=2000)
        self.truth: dict | None = None
        self.wake = asyncio.Event()

    def put(self, kind: str, rec: dict) -> None:
        if kind == "truth":
            self.truth = rec
        else:
            with contextlib.suppress(asyncio.QueueFull):
                self.queue.put_nowait((kind, rec))
        self.wake.set()


def make_app(source: Recording | LiveFeed | RunDirFeed, max_fps: float = 10.0) -> Starlette:
    pages: set[_Page] = set()
    loop_box: list[asyncio.AbstractEventLoop] = []

    async def index(_request):
        return FileResponse(STATIC / "index.html")

    async def favicon(_request):
        return Response(status_code=204)

    async def scene(_request):
        return JSONResponse(source.scene())

    async def recording(_request):
        if not isinstance(source, Recording):
            return JSONResponse({"error": "live view: no recording"}, status_code=404)
        return JSONResponse(source.records())

    async def recognition(_request):
        return JSONResponse(await asyncio.to_thread(source.recognitions))

    async def ws(websocket: WebSocket):
        await websocket.accept()
        if not isinstance(source, (LiveFeed, RunDirFeed)):
            await websocket.close(code=1000)
            return
        page = _Page()
        for kind, rec in source.snapshot():
            page.put(kind, rec)
        pages.add(page)
        period = 1.0 / max_fps
        try:
            while True:
                await page.wake.wait()
                page.wake.clear()
                while not page.queue.empty():
                    kind, rec = page.queue.get_nowait()
                    await websocket.send_json({"kind": kind, "data": rec})
                if page.truth is not None:
                    rec, page.truth = page.truth, None
                    await websocket.send_json({"kind": "truth", "data": rec})
                    await asyncio.sleep(period)
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            pages.discard(page)

    def on_record(kind: str, rec: dict) -> None:  # Zenoh's threads
        if loop_box:
            loop_box[0].call_soon_threadsafe(lambda: [p.put(kind, rec) for p in list(pages)])

    @contextlib.asynccontextmanager
    async def lifespan(_app):
        loop_box.append(asyncio.get_running_loop())
        if isinstance(source, (LiveFeed, RunDirFeed)):
            source.on_record = on_record
            source.start()
        try:
            yield
        finally:
            if isinstance(source, (LiveFeed, RunDirFeed)):
                source.on_record = None
                source.close()

    return Starlette(routes=[Route("/", index), Route("/favicon.ico", favicon), Route("/api/scene", scene),
                             Route("/api/recording", recording), Route("/api/recognitions", recognition),
                             WebSocketRoute("/ws", ws)],
                     lifespan=lifespan)


def serve(source: Recording | LiveFeed | RunDirFeed, host: str = "127.0.0.1", port: int = 8080,
          max_fps: float = 10.0, on_ready=None) -> None:
    """Serve the page until interrupted (Ctrl-C)."""
    import uvicorn

    config = uvicorn.Config(make_app(source, max_fps), host=host, port=port, log_level="warning",
                            lifespan="on")
    server = uvicorn.Server(config)
    if on_ready is not None:
        original = server.startup

        async def startup(sockets=None):
            await original(sockets=sockets)
            on_ready()

        server.startup = startup
    server.run()
