"""`explicable label serve|export|stats`: the web labelling app for people."""

from __future__ import annotations

import argparse
import json
import sys

from explicable.errors import InputError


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
    s.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    s.add_argument("--port", type=int, default=8765, help="port (default 8765)")
    s.set_defaults(func=run_serve)

    e = cmds.add_parser("export", help="the people's labels as a dataset",
                        description="One record per plan and annotator who labelled every "
                                    "step; source human:<id>, with the score.")
    e.add_argument("--db", required=True, metavar="FILE.sqlite")
    e.add_argument("--out", required=True, metavar="DATA", help="dataset to write")
    e.set_defaults(func=run_export)

    t = cmds.add_parser("stats", help="progress and agreement",
                        description="Progress per annotator, Fleiss' kappa on current labels, "
                                    "Cronbach's alpha between θ and the scores.")
    t.add_argument("--db", required=True, metavar="FILE.sqlite")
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
    m.add_argument("--task", required=True, help="the one task name explicable actions serve")
    m.add_argument("--out", required=True, metavar="DATA", help="labelled dataset to write")
    m.set_defaults(func=run_model)


def run_serve(args: argparse.Namespace) -> int:
    import uvicorn

    from explicable.labelling.server import create_app

    if not 0 < args.port < 65536:
        raise InputError(f"--port {args.port} is not a port number")
    app = create_app(args.data, args.db)
    n = len(app.state.study.storage.plans())
    sys.stderr.write(f"explicable label: {n} plans; answers in {args.db}; "
                     f"open http://{args.host}:{args.port}/\n")
    sys.stderr.flush()
    try:
        uvicorn.run(app, host=args.host, port=args.port, log_level="warning",
                    access_log=False)
    except OSError as exc:
        raise InputError(f"cannot listen on {args.host}:{args.port}: {exc}") from None
    return 0


def _storage(path: str):
    from explicable.labelling.storage import Storage

    return Storage(path, create=False)


def run_export(args: argparse.Namespace) -> int:
    from explicable.labelling.export import export_records
    from explicable.labels.records import write_dataset

    storage = _storage(args.db)
    records = export_records(storage)
    write_dataset(args.out, records)
    sys.stderr.write(f"{len(records)} labelled plans written to {args.out}\n")
    return 0


def run_stats(args: argparse.Namespace) -> int:
    from explicable.labelling.export import study_stats

    stats = study_stats(_storage(args.db))
    out = sys.stdout
    if args.json:
        out.write(json.dumps(stats, ensure_ascii=False) + "\n")
        return 0
    out.write(f"plans: {stats['plans']}   answers: {stats['answers']}   "
              f"annotators: {len(stats['annotators'])}\n")
    for a in stats["annotators"]:
        out.write(f"  #{a['id']} {a['name']}: {a['plans_labelled']}/{stats['plans']} "
                  f"labelled, {a['plans_scored']} scored, {a['steps_answered']} steps, "
                  f"last {a['last_activity'] or '-'}\n")
    k = stats["fleiss_kappa"]
    out.write("Fleiss' kappa (current labels): "
              + (f"{k['kappa']:.3f}" if k["kappa"] is not None else "n/a")
              + f" over {k['items']} steps with 2+ answers\n")
    c = stats["cronbach_alpha"]
    out.write("Cronbach's alpha (θ vs score): "
              + (f"{c['alpha']:.3f}" if c["alpha"] is not None else "n/a")
              + f" over {c['pairs']} scored plans\n")
    return 0


def run_model(args: argparse.Namespace) -> int:
    import dataclasses
    from pathlib import Path

    from explicable.datasets.labeller import ModelBasedLabeller
    from explicable.labels.records import read_dataset, write_dataset
    from explicable.model.ground import read_text

    human = read_text(args.human_domain, "human domain")
    records = read_dataset(args.data)
    out = []
    for n, rec in enumerate(records, 1):
        if not rec.problem:
            raise InputError(f"record {rec.id!r} has no 'problem'", args.data, n)
        labeller = ModelBasedLabeller(human, rec.problem, args.task,
                                      goal_atoms=rec.public_goal or None,
                                      domain_name=args.human_domain,
                                      problem_name=f"{args.data}:{n}")
        try:
            labels = labeller.label(rec.plan)
        except InputError as exc:
            raise InputError(f"record {rec.id!r}: {exc.message}", args.data, n) from None
        tasks = list(rec.tasks) if args.task in rec.tasks else [*rec.tasks, args.task]
        out.append(dataclasses.replace(rec, labels=labels, tasks=tasks,
                                       source="model-based"))
    write_dataset(Path(args.out), out)
    return 0
