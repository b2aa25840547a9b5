"""The labelling app's HTTP server (FastAPI): a JSON API, the participant's page and the
admin page.

API (all JSON; errors are ``{"error": "message"}`` with a 4xx status)::

    GET  /api/study                                the study's first page (consent, estimate)
    GET  /api/practice                             the practice plans (never recorded)
    POST /api/join          {"name"?, "params"?, "invitation"?} -> {"annotator", "token", ...}
    GET  /api/annotators/{id}                      progress
    GET  /api/annotators/{id}/next                 the open step / score / done (resume)
    GET  /api/annotators/{id}/step?plan=ID&step=K  an answered or the open step (review)
    POST /api/annotators/{id}/answers              {"plan", "step", "current", "next",
                                                    "revision"?}
    POST /api/annotators/{id}/scores               {"plan", "score"}
    POST /api/annotators/{id}/withdraw             delete my answers
    GET  /api/admin/progress                       progress, flags, agreement (admin token)
    GET  /api/admin/export                         the export as JSON Lines (admin token)
    GET  /api/admin/invitations                    invitation links (admin token)
    POST /api/admin/participants/{id}              {"excluded": bool} (admin token)

Every ``/api/annotators/{id}`` call needs ``Authorization: Bearer <token>``, every
``/api/admin`` call the admin token printed at start. Bodies larger than :data:`MAX_BODY`
bytes get 413; a ``Host`` header naming another host gets 400 (DNS rebinding). FastAPI's
OpenAPI description is at ``/openapi.json`` and ``/docs``.
"""

from __future__ import annotations

import json
import logging
import secrets
from collections.abc import Iterable
from pathlib import Path
from typing import Annotated, Any

from fastapi import FastAPI, Header, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, StrictBool, StrictInt, StrictStr
from starlette.exceptions import HTTPException as StarletteHTTPException

from explicable.labelling.config import StudyConfig
from explicable.labelling.export import Settings, export_records, study_stats
from explicable.labelling.study import Study, StudyError
from explicable.labelling.text import valid_unicode
from explicable.labels.records import dumps_dataset

#: the largest request body accepted (bytes)
MAX_BODY = 16 * 1024

STATIC = Path(__file__).parent / "static"
log = logging.getLogger("explicable.labelling")

#: a string of a request: lone surrogates (invalid Unicode) are refused with 422
Text = Annotated[StrictStr, AfterValidator(valid_unicode)]

#: the ``Authorization: Bearer <token>`` header
Auth = Annotated[str | None, Header(description="Bearer <token> from POST /api/join")]


class ErrorResponse(JSONResponse):
    """JSON with every non-ASCII character escaped (an error may quote bad input)."""

    def render(self, content: Any) -> bytes:
        return json.dumps(content, ensure_ascii=True).encode("ascii")


def _error(status: int, message: str) -> ErrorResponse:
    return ErrorResponse({"error": message}, status_code=status)


class JoinIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    name: Text | None = Field(None, description="the participant's name (1-80 characters; "
                                                "required when the study asks for it)")
    params: dict[Text, Text] = Field(default_factory=dict,
                                     description="recruitment-platform URL parameters "
                                                 "(PROLIFIC_PID, STUDY_ID, SESSION_ID, ...)")
    invitation: Text | None = Field(None, description="the invitation token of the link")


class JoinOut(BaseModel):
    annotator: int
    pseudonym: str
    name: str
    token: str
    resumed: bool


class AnswerIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    plan: Text = Field(description="the plan's record id")
    step: StrictInt = Field(description="0 = the start, i = action a_i")
    current: list[Text] = Field(description="tasks the action serves; [] = can't explain")
    next: list[Text] = Field(description="tasks expected next; [] = can't tell / "
                                         "nothing left")
    revision: StrictInt | None = Field(None, description="the revision of this step's answer "
                                                         "the client saw (0: none); 409 when "
                                                         "it changed meanwhile")


class ScoreIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    plan: Text
    score: StrictInt = Field(description="1 (incomprehensible) .. 10 (perfectly clear)")


class ExcludeIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    excluded: StrictBool


class HostCheck:
    """ASGI middleware: answer 400 to a request whose ``Host`` is not one of ``allowed``
    (``"*"`` allows any), so a web page elsewhere cannot reach the app through DNS
    rebinding."""

    def __init__(self, app, allowed: Iterable[str] = ("127.0.0.1", "localhost")):
        self.app = app
        self.allowed = {h.lower().strip("[]") for h in allowed}

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http" or "*" in self.allowed:
            return await self.app(scope, receive, send)
        host = None
        for name, value in scope.get("headers", []):
            if name == b"host":
                host = value.decode("latin-1").strip().lower()
        if host is not None:
            if host.startswith("["):
                host = host[1:].split("]", 1)[0]
            elif host.count(":") == 1:
                host = host.split(":", 1)[0]
        if host not in self.allowed:
            return await _send_error(send, 400, "this server answers only to the host "
                                                "names it was started for (Host header "
                                                "not allowed)")
        return await self.app(scope, receive, send)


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
        msg = str(e.get("msg", "")).removeprefix("Value error, ")
        parts.append(f"{loc or 'body'}: {msg}")
    return 422, "invalid request: " + "; ".join(parts)


def _token(authorization: str | None) -> str | None:
    if not authorization:
        return None
    scheme, _, value = authorization.partition(" ")
    return value.strip() if scheme.lower() == "bearer" else None


def _client(request: Request) -> str:
    return request.client.host if request.client else ""


def create_app(dataset_path: str | Path, db_path: str | Path,
               config: StudyConfig | None = None, *,
               allowed_hosts: Iterable[str] = ("127.0.0.1", "localhost", "::1"),
               admin_token: str | None = None) -> FastAPI:
    """The app for the plans of ``dataset_path``, storing answers in ``db_path``, run as
    the study file ``config`` says (defaults without one).

    Raises :class:`~explicable.errors.InputError` for a bad dataset, study file or
    database. ``app.state.admin_token`` is the admin view's token (random unless given)."""
    study = Study.open(dataset_path, db_path, config)
    Settings.store(study.storage, study.config)
    admin = admin_token or secrets.token_urlsafe(24)
    app = FastAPI(title="explicable labelling", version="2",
                  description="Label robot plans step by step: the task each action serves "
                              "and the task expected next; then score the plan.")
    app.state.study = study
    app.state.admin_token = admin
    app.add_middleware(BodyLimit)
    app.add_middleware(HostCheck, allowed=allowed_hosts)

    @app.exception_handler(StudyError)
    async def _study_error(request: Request, exc: StudyError):
        return _error(exc.status, exc.message)

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError):
        return _error(*_validation_message(exc))

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        return _error(exc.status_code, str(exc.detail))

    @app.exception_handler(Exception)
    async def _crash(request: Request, exc: Exception):  # pragma: no cover - a bug
        log.exception("internal error")
        return _error(500, "internal error")

    def page(name: str) -> FileResponse:
        return FileResponse(STATIC / name, headers={
            "Cache-Control": "no-cache", "Referrer-Policy": "no-referrer",
            "X-Content-Type-Options": "nosniff",
            "Content-Security-Policy": "default-src 'self'; img-src 'self' data:; "
                                       "frame-ancestors 'none'"})

    @app.api_route("/", methods=["GET", "HEAD"], include_in_schema=False)
    def index() -> FileResponse:
        return page("index.html")

    @app.api_route("/admin", methods=["GET", "HEAD"], include_in_schema=False)
    def admin_page() -> FileResponse:
        return page("admin.html")

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon() -> Response:
        return Response(status_code=204)

    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/api/health")
    def health() -> dict[str, Any]:
        return {"ok": True, "plans": len(study.storage.plans())}

    @app.get("/api/study")
    def info() -> dict[str, Any]:
        return study.info()

    @app.get("/api/practice")
    def practice() -> dict[str, Any]:
        return {"plans": study.practice_plans()}

    @app.post("/api/join", status_code=201, response_model=JoinOut)
    def join(body: JoinIn, request: Request) -> JoinOut:
        a, resumed = study.join(body.name, body.params, body.invitation, _client(request))
        return JoinOut(annotator=a.id, pseudonym=a.pseudonym, name=a.name, token=a.token,
                       resumed=resumed)

    @app.get("/api/annotators/{annotator_id}")
    def me(annotator_id: int, authorization: Auth = None) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        return {"annotator": a.id, "pseudonym": a.pseudonym, "name": a.name,
                "progress": study.progress(a)}

    @app.get("/api/annotators/{annotator_id}/next")
    def next_item(annotator_id: int, authorization: Auth = None) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        return study.next_view(a)

    @app.get("/api/annotators/{annotator_id}/step")
    def step(annotator_id: int, plan: Annotated[str, Query()], step: Annotated[int, Query()],
             authorization: Auth = None) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        try:
            valid_unicode(plan)
        except ValueError as exc:
            raise StudyError(422, f"plan: {exc}") from None
        return study.step_view(a, plan, step)

    @app.post("/api/annotators/{annotator_id}/answers")
    def answer(annotator_id: int, body: AnswerIn, authorization: Auth = None
               ) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        with study.storage.transaction():  # the answer and the next step's view: one commit
            label, rev = study.answer(a, body.plan, body.step, body.current, body.next,
                                      body.revision)
            view = study.next_view(a)
        return {"saved": {"plan": body.plan, "step": body.step, "revision": rev,
                          **label.to_json()}, "next": view}

    @app.post("/api/annotators/{annotator_id}/scores")
    def score(annotator_id: int, body: ScoreIn, authorization: Auth = None
              ) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        with study.storage.transaction():
            value = study.score(a, body.plan, body.score)
            view = study.next_view(a)
        return {"saved": {"plan": body.plan, "score": value}, "next": view}

    @app.post("/api/annotators/{annotator_id}/withdraw")
    def withdraw(annotator_id: int, authorization: Auth = None) -> dict[str, Any]:
        a = study.authorize(annotator_id, _token(authorization))
        study.withdraw(a)
        return {"withdrawn": True}

    # -- admin -------------------------------------------------------------------------
    def check_admin(authorization: str | None) -> None:
        token = _token(authorization)
        if not token:
            raise StudyError(401, "missing admin token: open the admin link printed when "
                                  "the server started")
        if not secrets.compare_digest(token.encode(), admin.encode()):
            raise StudyError(403, "wrong admin token")

    @app.get("/api/admin/progress")
    def admin_progress(authorization: Auth = None) -> dict[str, Any]:
        check_admin(authorization)
        return {"title": study.config["title"], **study_stats(study.storage)}

    @app.get("/api/admin/export")
    def admin_export(authorization: Auth = None,
                     answer: Annotated[str | None, Query(pattern="^(first|last)$")] = None
                     ) -> Response:
        check_admin(authorization)
        text = dumps_dataset(export_records(study.storage, Settings.of(study.storage,
                                                                       answer=answer)))
        return Response(text, media_type="application/x-ndjson", headers={
            "Content-Disposition": 'attachment; filename="labels.jsonl"'})

    @app.get("/api/admin/invitations")
    def admin_invitations(authorization: Auth = None) -> dict[str, Any]:
        check_admin(authorization)
        if study.config["participants"]["mode"] != "invite":
            return {"invitations": []}
        tokens = study.storage.ensure_invitations(study.config["participants"]["invitations"])
        used = {t for t in tokens if study.storage.participant_by_invitation(t) is not None}
        return {"invitations": [{"token": t, "used": t in used} for t in tokens]}

    @app.post("/api/admin/participants/{participant_id}")
    def admin_exclude(participant_id: int, body: ExcludeIn, authorization: Auth = None
                      ) -> dict[str, Any]:
        check_admin(authorization)
        if study.storage.participant(participant_id) is None:
            raise StudyError(404, f"no participant {participant_id}")
        study.storage.set_excluded(participant_id, body.excluded)
        return {"participant": participant_id, "excluded": body.excluded}

    return app
