"""The labelling app's HTTP server (FastAPI): a JSON API and the static page.

API (all JSON; errors are ``{"error": "message"}`` with a 4xx status)::

    POST /api/join                                 {"name"} -> {"annotator", "name", "token"}
    GET  /api/annotators/{id}                      progress
    GET  /api/annotators/{id}/next                 the open step / score / done (resume)
    GET  /api/annotators/{id}/step?plan=ID&step=K  an answered or the open step (review)
    POST /api/annotators/{id}/answers              {"plan", "step", "current", "next"}
    POST /api/annotators/{id}/scores               {"plan", "score"}

Every ``/api/annotators/{id}`` call needs ``Authorization: Bearer <token>``. Bodies larger
than :data:`MAX_BODY` bytes get 413. FastAPI's OpenAPI description is at ``/openapi.json``
and ``/docs``.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Annotated, Any

from fastapi import FastAPI, Header, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr
from starlette.exceptions import HTTPException as StarletteHTTPException

from explicable.labelling.study import Study, StudyError

#: the largest request body accepted (bytes)
MAX_BODY = 16 * 1024

STATIC = Path(__file__).parent / "static"
log = logging.getLogger("explicable.labelling")


#: the ``Authorization: Bearer <token>`` header
Auth = Annotated[str | None, Header(description="Bearer <token> from POST /api/join")]


class JoinIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: StrictStr = Field(description="the annotator's name (1-80 characters)")


class JoinOut(BaseModel):
    annotator: int
    name: str
    token: str


class AnswerIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    plan: StrictStr = Field(description="the plan's record id")
    step: StrictInt = Field(description="0 = the start, i = action a_i")
    current: list[StrictStr] = Field(description="tasks the action serves; [] = can't explain")
    next: list[StrictStr] = Field(description="tasks expected next; [] = can't tell / "
                                              "nothing left")


class ScoreIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    plan: StrictStr
    score: StrictInt = Field(description="1 (incomprehensible) .. 10 (perfectly clear)")


class BodyLimit:
    """ASGI middleware: refuse request bodies over ``limit`` bytes with 413."""

    def __init__(self, app, limit: int = MAX_BODY):
        self.app, self.limit = app, limit

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        for name, value in scope.get("headers", []):
            if name == b"content-length":
                try:
                    too_big = int(value) > self.limit
                except ValueError:
                    return await _send_error(send, 400, "bad Content-Length header")
                if too_big:
                    return await _send_error(send, 413, f"request body larger than "
                                                        f"{self.limit} bytes")
        chunks, size, more = [], 0, True
        while more:
            msg = await receive()
            if msg["type"] == "http.disconnect":
                return None
            body = msg.get("body", b"")
            size += len(body)
            if size > self.limit:
                return await _send_error(send, 413, f"request body larger than "
                                                    f"{self.limit} bytes")
            chunks.append(body)
            more = msg.get("more_body", False)
        replay = [{"type": "http.request", "body": b"".join(chunks), "more_body": False}]

        async def receive_again():
            if replay:
                return replay.pop()
            return await receive()

        return await self.app(scope, receive_again, send)


async def _send_error(send, status: int, message: str) -> None:
    body = json.dumps({"error": message}).encode()
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"),
                            (b"content-length", str(len(body)).encode()),
                            (b"connection", b"close")]})
    await send({"type": "http.response.body", "body": body})


def _validation_message(exc: RequestValidationError) -> tuple[int, str]:
    errors = exc.errors()
    for e in errors:
        if e.get("type") == "json_invalid":
            return 400, f"malformed JSON: {e.get('ctx', {}).get('error', e.get('msg'))}"
    parts = []
    for e in errors[:5]:
        loc = ".".join(str(x) for x in e.get("loc", ()) if x != "body")
        if e.get("type") == "missing" and not loc:
            parts.append("a JSON body is required")
            continue
        parts.append(f"{loc or 'body'}: {e.get('msg')}")
    return 422, "invalid request: " + "; ".join(parts)


def _token(authorization: str | None) -> str | None:
    if not authorization:
        return None
    scheme, _, value = authorization.partition(" ")
    return value.strip() if scheme.lower() == "bearer" else None


def create_app(dataset_path: str | Path, db_path: str | Path) -> FastAPI:
    """The app for the plans of ``dataset_path``, storing answers in ``db_path``.

    Raises :class:`~explicable.errors.InputError` for a bad dataset or database."""
    study = Study.open(dataset_path, db_path)
    app = FastAPI(title="explicable labelling", version="1",
                  description="Label robot plans step by step: the task each action serves "
                              "and the task expected next; then score the plan.")
    app.state.study = study
    app.add_middleware(BodyLimit)

    @app.exception_handler(StudyError)
    async def _study_error(request: Request, exc: StudyError):
        return JSONResponse({"error": exc.message}, status_code=exc.status)

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError):
        status, message = _validation_message(exc)
        return JSONResponse({"error": message}, status_code=status)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        return JSONResponse({"error": str(exc.detail)}, status_code=exc.status_code)

    @app.exception_handler(Exception)
    async def _crash(request: Request, exc: Exception):  # pragma: no cover - a bug
        log.exception("internal error")
        return JSONResponse({"error": "internal error"}, status_code=500)

    @app.get("/", include_in_schema=False)
    def index() -> FileResponse:
        return FileResponse(STATIC / "index.html", headers={"Cache-Control": "no-cache"})

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon() -> Response:
        return Response(status_code=204)

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/api/health")
    def health() -> dict[str, Any]:
        return {"ok": True, "plans": len(study.storage.plans())}

    @app.post("/api/join", status_code=201, response_model=JoinOut)
    def join(body: JoinIn) -> JoinOut:
        a = study.join(body.name)
        return JoinOut(annotator=a.id, name=a.name, token=a.token)

    @app.get("/api/annotators/{annotator_id}")
    def me(annotator_id: int, authorization: Auth = None) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        return {"annotator": a.id, "name": a.name, "progress": study.progress(a)}

    @app.get("/api/annotators/{annotator_id}/next")
    def next_item(annotator_id: int, authorization: Auth = None) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        return study.next_view(a)

    @app.get("/api/annotators/{annotator_id}/step")
    def step(annotator_id: int, plan: Annotated[str, Query()], step: Annotated[int, Query()],
             authorization: Auth = None) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        return study.step_view(a, plan, step)

    @app.post("/api/annotators/{annotator_id}/answers")
    def answer(annotator_id: int, body: AnswerIn, authorization: Auth = None
               ) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        label = study.answer(a, body.plan, body.step, body.current, body.next)
        return {"saved": {"plan": body.plan, "step": body.step, **label.to_json()},
                "next": study.next_view(a)}

    @app.post("/api/annotators/{annotator_id}/scores")
    def score(annotator_id: int, body: ScoreIn, authorization: Auth = None
              ) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        value = study.score(a, body.plan, body.score)
        return {"saved": {"plan": body.plan, "score": value}, "next": study.next_view(a)}

    return app
