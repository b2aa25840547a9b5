"""`explicable label serve|export|stats`: the web labelling app for people."""

from __future__ import annotations

import argparse
import json
import math
import socket
import sys

from explicable.commands.records import add_human_arguments
from explicable.errors import InputError
from explicable.fileio import refuse_input_as_output
from explicable.wording import plural


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("label", help="the web labelling app for people (serve, export, stats)",
                       description="Collect people's labels of plans in a browser.")
    cmds = p.add_subparsers(dest="label_command", metavar="ACTION",
                            parser_class=type(p))
    cmds.required = True

    s = cmds.add_parser("serve", help="run the labelling web app",
                        description="Serve the plans of DATA for labelling; answers go to "
                                    "the SQLite database --db (created when missing).")
    s.add_argument("data", metavar="DATA", help="dataset (JSON Lines) of the plans to label")
    s.add_argument("--db", required=True, metavar="FILE.sqlite", help="the answers database")
    s.add_argument("--study", metavar="STUDY.toml",
                   help="the study file: consent and debrief pages, participants, "
                        "assignment, checks, export (docs/labelling.md); defaults without")
    s.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    s.add_argument("--port", type=int, default=8765, help="port (default 8765)")
    s.add_argument("--allow-host", action="append", default=[], metavar="NAME",
                   help="a further host name the page may be reached by (the Host header; "
                        "repeatable; '*' allows any)")
    s.set_defaults(func=run_serve)

    e = cmds.add_parser("export", help="the people's labels as a dataset",
                        description="One record per plan and annotator who labelled every "
                                    "step; source human:<id>, with the score.")
    e.add_argument("--db", required=True, metavar="FILE.sqlite",
                   help="the answers database of label serve")
    e.add_argument("--out", required=True, metavar="DATA", help="dataset to write")
    e.add_argument("--answer", choices=("first", "last"),
                   help="which answer of a revised step counts (default: the study file's)")
    e.set_defaults(func=run_export)

    t = cmds.add_parser("stats", help="progress and agreement",
                        description="Progress per annotator, Fleiss' kappa on current labels, "
                                    "Cronbach's alpha between θ and the scores.")
    t.add_argument("--db", required=True, metavar="FILE.sqlite",
                   help="the answers database of label serve")
    t.add_argument("--json", action="store_true", help="print one JSON object")
    t.set_defaults(func=run_stats)

    m = cmds.add_parser("model", help="label plans with the model-based labeller",
                        description="Label each plan of DATA like a human whose model is "
                                    "HUMAN.pddl (spec 3.4): an action serves TASK when it "
                                    "shortens the optimal unit-cost distance to the public "
                                    "goal in that model.")
    m.add_argument("data", metavar="DATA", help="dataset (JSON Lines) with plans to label")
    m.add_argument("--human-domain", required=True, metavar="HUMAN.pddl",
                   help="the human's view of the domain (e.g. the agent's with unit costs)")
    m.add_argument("--task", action="append", default=[], metavar="[PART=]TASK",
                   help="a task and the part of the public goal it names: TASK (all of "
                        "it), PREDICATE=TASK (its atoms of that predicate, e.g. "
                        "delivered=DELIVER) or '(atom) (atom)=TASK'; repeat for several "
                        "tasks (spec 3.4). Default: the record's 'task_goals' (an object "
                        "TASK -> predicate or list of atoms), else its one task")
    m.add_argument("--tasks", action="append", default=[], metavar="SPEC,SPEC",
                   help="several --task values separated by commas")
    m.add_argument("--ties", choices=("all", "none"), default="all",
                   help="when the distances of several tasks fall at once, the current "
                        "label is all of them (default) or none (the rover's rule)")
    add_human_arguments(m)
    m.add_argument("--json", action="store_true",
                   help="print one JSON object per record: {\"id\", \"time_s\", "
                        "\"methods\", \"human\", \"model\", \"distance\", \"method\", "
                        "\"tasks\"} (the goal's parts and symmetric objects, which method "
                        "gave each state's distance)")
    m.add_argument("--quiet", action="store_true", help="no progress bar")
    m.add_argument("--out", required=True, metavar="DATA", help="labelled dataset to write")
    m.set_defaults(func=run_model)


def _listen(host: str, port: int) -> socket.socket:
    """A socket bound to host:port, before anything else is done (InputError if taken)."""
    try:
        info = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    except (socket.gaierror, UnicodeError) as exc:
        raise InputError(f"--host {host}: cannot resolve: {exc}") from None
    sock = socket.socket(info[0], socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(info[4])
        sock.listen(128)
    except OSError as exc:
        sock.close()
        raise InputError(f"cannot listen on {host}:{port}: {exc.strerror or exc}") from None
    sock.set_inheritable(True)
    return sock


def run_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from explicable.labelling.config import load_study
    from explicable.labelling.server import create_app

    if not 0 < args.port < 65536:
        raise InputError(f"--port {args.port} is not a port number")
    config = load_study(args.study)
    sock = _listen(args.host, args.port)  # before the database is created
    try:
        hosts = {"127.0.0.1", "localhost", "::1", args.host, *args.allow_host}
        app = create_app(args.data, args.db, config, allowed_hosts=hosts)
        study = app.state.study
        host = f"[{args.host}]" if ":" in args.host else args.host
        url = f"http://{host}:{args.port}"
        n = len(study.storage.plans())
        lines = [f"explicable label: {plural(n, 'plan')}; answers in {args.db}",
                 f"participants: {url}/",
                 f"admin (keep this link private): {url}/admin#{app.state.admin_token}"]
        if config["participants"]["mode"] == "invite":
            lines.append(f"invitation links: see the admin page "
                         f"({config['participants']['invitations']} links)")
        sys.stderr.write("\n".join(lines) + "\n")
        sys.stderr.flush()
        server = uvicorn.Server(uvicorn.Config(app, log_level="warning", access_log=False))
        server.run(sockets=[sock])
    finally:
        sock.close()
    return 0


def _storage(path: str):
    from explicable.labelling.storage import Storage

    return Storage(path, writable=False)


def run_export(args: argparse.Namespace) -> int:
    from explicable.labelling.export import Settings, export_records
    from explicable.labels.records import write_dataset

    db = str(args.db)
    # the database and SQLite's files beside it hold the people's answers
    refuse_input_as_output(args.out, db, db + "-wal", db + "-shm", db + "-journal")
    storage = _storage(args.db)
    records = export_records(storage, Settings.of(storage, answer=args.answer))
    write_dataset(args.out, records)
    sys.stderr.write(f"{plural(len(records), 'labelled plan')} written to {args.out}\n")
    return 0


def run_stats(args: argparse.Namespace) -> int:
    from explicable.labelling.export import study_stats
    from explicable.labelling.text import printable

    stats = study_stats(_storage(args.db))
    out = sys.stdout
    if args.json:
        out.write(json.dumps(stats, ensure_ascii=True) + "\n")
        return 0
    people = stats["annotators"]
    out.write(f"plans: {stats['plans']}   answers: {stats['answers']}   "
              f"annotators: {len(people)}\n")
    for a in people:
        state = ("withdrawn" if a["withdrawn"] else "excluded" if a["excluded"]
                 else "finished" if a["finished"] else "")
        flags = ", ".join(a["flags"])
        name = printable(a["name"])
        out.write(f"  {a['pseudonym']} {name}: {a['plans_labelled']}/{a['plans']} "
                  f"labelled, {a['plans_scored']} scored, {plural(a['steps_answered'], 'step')}, "
                  f"last {a['last_activity'] or '-'}"
                  + (f" [{state}]" if state else "") + (f" flags: {flags}" if flags else "")
                  + "\n")
    k = stats["fleiss_kappa"]
    out.write("Fleiss' kappa (current labels): "
              + (f"{k['kappa']:.3f}" if k["kappa"] is not None else "n/a")
              + f" over {plural(k['items'], 'step')} with 2+ answers\n")
    c = stats["cronbach_alpha"]
    out.write("Cronbach's alpha (θ vs score): "
              + (f"{c['alpha']:.3f}" if c["alpha"] is not None else "n/a")
              + f" over {plural(c['pairs'], 'scored plan')}\n")
    return 0


def _record_tasks(rec, where: str, line: int) -> list:
    """The task specs of a record without ``--task``
    (:func:`explicable.datasets.vocabulary.task_specs`), errors naming its line."""
    from explicable.datasets.vocabulary import task_specs

    try:
        return task_specs(rec)
    except InputError as exc:
        raise InputError(exc.message, where, line) from None


def run_model(args: argparse.Namespace) -> int:
    import dataclasses
    import time
    from collections import Counter
    from pathlib import Path

    from explicable.console import progress
    from explicable.datasets.labeller import ModelBasedLabeller, parse_tasks
    from explicable.labels.records import iter_dataset_lines, write_dataset
    from explicable.model.ground import read_text

    if args.max_states < 1:
        raise InputError(f"--max-states must be at least 1, not {args.max_states}")
    if not 0 < args.fd_time_limit < math.inf:  # NaN too
        raise InputError(f"--fd-time-limit must be a positive number of seconds, not "
                         f"{args.fd_time_limit}")
    refuse_input_as_output(args.out, args.human_domain)
    human = read_text(args.human_domain, "human domain")
    specs = parse_tasks([*args.task, *args.tasks])
    records = list(iter_dataset_lines(args.data))
    out = []
    # one labeller per problem, public goal and tasks: its distance tables serve every
    # plan of the problem
    labellers: dict[tuple, ModelBasedLabeller] = {}
    for n, rec in progress(records, len(records), "labelling", args.quiet, unit="plan"):
        if not rec.problem:
            raise InputError(f"record {rec.id!r} has no 'problem'", args.data, n)
        tasks = specs or _record_tasks(rec, args.data, n)
        key = (rec.problem, tuple(rec.public_goal), tuple(tasks))
        start = time.perf_counter()
        try:
            labeller = labellers.get(key)
            if labeller is None:
                labeller = labellers[key] = ModelBasedLabeller(
                    human, rec.problem, tasks, goal_atoms=rec.public_goal or None,
                    ties=args.ties, human=args.human, max_states=args.max_states,
                    fd_time_limit=args.fd_time_limit, fallback=args.fallback,
                    domain_name=args.human_domain, problem_name=f"{args.data}:{n}")
                if labeller.uncovered:
                    sys.stderr.write(f"warning: {args.data}:{n}: no task names the public "
                                     f"atom(s) {' '.join(labeller.uncovered)}: they count "
                                     "for whether an action is explicable, but no action "
                                     "is labelled with a task for them (add a --task)\n")
            labels, info = labeller.label_with_info(rec.plan, quiet=args.quiet)
        except InputError as exc:
            if exc.where == args.human_domain:  # the human domain's own fault
                raise
            raise InputError(f"record {rec.id!r}: {exc.message}", args.data, n) from None
        except RuntimeError as exc:  # Fast Downward could not answer within its limit
            raise InputError(f"record {rec.id!r}: {exc} (a larger --fd-time-limit, "
                             "--human bounded, or --fallback bounded for such plans)",
                             args.data, n) from None
        if "fallback" in info:
            sys.stderr.write(f"warning: {args.data}:{n}: record {rec.id!r} labelled by the "
                             f"bounded human: {info['fallback']['reason']}\n")
        if args.json:
            used = Counter(info["method"])
            row = {"id": rec.id, "time_s": round(time.perf_counter() - start, 6),
                   "methods": dict(sorted(used.items())), **info}
            sys.stdout.write(json.dumps(row) + "\n")
        names = list(rec.tasks) + [t for t in labeller.task_names if t not in rec.tasks]
        out.append(dataclasses.replace(rec, labels=labels, tasks=names,
                                       source="model-based"))
    write_dataset(Path(args.out), out)
    return 0
