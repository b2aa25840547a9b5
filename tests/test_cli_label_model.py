"""`explicable label model`: several tasks from the command line or the dataset (spec 3.4)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from explicable.labels.records import Record, read_dataset, write_dataset
from test_humans import DOMAIN, problem

EXE = str(Path(sys.executable).with_name("explicable"))
PLAN = ["(move l1 l0)", "(move l0 l1)", "(move l1 l2)", "(move l2 l3)", "(move l3 l4)"]
EXPECTED = ["START/LEFT", "LEFT/RIGHT", "RIGHT/RIGHT", "RIGHT/RIGHT", "RIGHT/RIGHT",
            "RIGHT/-"]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([EXE, *args], capture_output=True, text=True, timeout=120)


def setup(tmp_path: Path, **extra) -> tuple[str, str]:
    (tmp_path / "corridor.pddl").write_text(DOMAIN)
    text = problem("l1", "(and (visited l0) (visited l4))", jump=False)
    rec = Record(id="r0", domain="corridor.pddl", plan=PLAN, tasks=extra.pop("tasks", []),
                 problem=text, extra=extra)
    write_dataset(tmp_path / "in.jsonl", [rec])
    return str(tmp_path / "in.jsonl"), str(tmp_path / "corridor.pddl")


def keys(path: Path) -> list[str]:
    (rec,) = read_dataset(path)
    return [lp.key() for lp in rec.labels]


def test_tasks_from_the_command_line(tmp_path):
    data, dom = setup(tmp_path)
    out = tmp_path / "out.jsonl"
    for flags in (["--task", "(visited l0)=LEFT", "--task", "(visited l4)=RIGHT"],
                  ["--tasks", "(visited l0)=LEFT,(visited l4)=RIGHT"]):
        proc = run("label", "model", data, "--human-domain", dom, *flags, "--out", str(out))
        assert proc.returncode == 0, proc.stderr
        assert keys(out) == EXPECTED
        assert json.loads(out.read_text())["tasks"] == ["LEFT", "RIGHT"]


def test_tasks_from_the_dataset(tmp_path):
    data, dom = setup(tmp_path, tasks=["LEFT", "RIGHT"],
                      task_goals={"LEFT": ["(visited l0)"], "RIGHT": ["(visited l4)"]})
    out = tmp_path / "out.jsonl"
    proc = run("label", "model", data, "--human-domain", dom, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert keys(out) == EXPECTED
    # by predicate: one task for both atoms; visiting l0 first lowers d, so VISIT/VISIT
    data, dom = setup(tmp_path, tasks=["VISIT"], task_goals={"VISIT": "visited"})
    assert run("label", "model", data, "--human-domain", dom, "--out", str(out)).returncode == 0
    assert keys(out) == ["START/VISIT"] + ["VISIT/VISIT"] * 4 + ["VISIT/-"]


def test_bad_tasks_are_one_error_line(tmp_path):
    out = tmp_path / "out.jsonl"
    data, dom = setup(tmp_path, tasks=["LEFT", "RIGHT"])
    proc = run("label", "model", data, "--human-domain", dom, "--out", str(out))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "no 'task_goals'" in proc.stderr and "in.jsonl:1" in proc.stderr
    proc = run("label", "model", data, "--human-domain", dom, "--task", "holding=X",
               "--out", str(out))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "predicate 'holding'" in proc.stderr
    data, dom = setup(tmp_path, tasks=["A"], task_goals={"A": 3})
    proc = run("label", "model", data, "--human-domain", dom, "--out", str(out))
    assert proc.returncode == 2 and "'task_goals' of 'A'" in proc.stderr
    assert not out.exists()


def test_json_reports_the_method_and_bounded_human(tmp_path):
    data, dom = setup(tmp_path)
    out = tmp_path / "out.jsonl"
    proc = run("label", "model", data, "--human-domain", dom, "--task", "VISIT", "--json",
               "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    row = json.loads(proc.stdout)
    assert row["id"] == "r0" and row["human"] == "exact"
    assert row["distance"] == [5, 4, 3, 2, 1, 0] and set(row["method"]) == {"table", "goal"}
    assert row["methods"] == {"goal": 1, "table": 5} and row["time_s"] >= 0
    proc = run("label", "model", data, "--human-domain", dom, "--task", "VISIT", "--json",
               "--human", "bounded", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["distance"] == [4, 4, 3, 2, 1, 0]
    assert keys(out)[1] == "-/-"


def test_progress_on_a_terminal_and_ctrl_c(tmp_path):
    """On a terminal a bar appears within 2 s; Ctrl-C ends the command with one error
    line and exit code 130, and no output file is left."""
    import fcntl
    import os
    import pty
    import select
    import signal
    import struct
    import termios
    import time

    from explicable.domains.transport import LOGISTICS_DOMAIN, logistics_problem

    g = logistics_problem(3, seed=1)
    (tmp_path / "log.pddl").write_text(LOGISTICS_DOMAIN)
    # plans whose states no table covers (--max-states 1): Fast Downward state by state
    from explicable.model.ground import ground_texts
    from explicable.search import ff

    plan = ff.solve(ground_texts(LOGISTICS_DOMAIN, g.problem)).names
    # enough work (about 15 s) that the command is still running when Ctrl-C comes, even
    # when a loaded machine slows its start-up more than its labelling
    recs = [Record(id=f"r{i}", domain="log.pddl", plan=plan[:len(plan) - i % 10],
                   tasks=["DELIVER"], problem=g.problem + f"\n; variant {i}",
                   public_goal=g.public_goal)
            for i in range(150)]
    write_dataset(tmp_path / "in.jsonl", recs)
    out = tmp_path / "out.jsonl"
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    # (a test run started in the background of a shell without job control inherits
    # SIGINT ignored, and Python then installs no KeyboardInterrupt for it: the command
    # gets the default disposition, as from a terminal)
    proc = subprocess.Popen([EXE, "label", "model", str(tmp_path / "in.jsonl"),
                             "--human-domain", str(tmp_path / "log.pddl"), "--max-states", "1",
                             "--out", str(out)], stderr=slave, stdout=subprocess.DEVNULL,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    os.close(slave)
    seen = b""
    start = time.monotonic()
    while b"labelling" not in seen and time.monotonic() - start < 20:
        ready, _, _ = select.select([master], [], [], 0.5)
        if ready:
            seen += os.read(master, 4096)
    assert proc.poll() is None, seen
    assert b"labelling" in seen and b"plan" in seen
    assert time.monotonic() - start < 10
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=30) == 130
    rest = b""
    while True:
        ready, _, _ = select.select([master], [], [], 0.5)
        if not ready:
            break
        try:
            chunk = os.read(master, 4096)
        except OSError:
            break
        if not chunk:
            break
        rest += chunk
    os.close(master)
    text = (seen + rest).decode(errors="replace")
    lines = [ln for ln in text.replace("\r", "\n").splitlines() if "error" in ln]
    assert lines == ["error: interrupted"], text
    assert not out.exists()
    assert not list(tmp_path.glob("*.tmp*"))


def test_errors_name_the_human_domain_or_the_records_line(tmp_path):
    """A broken human domain is its own file's error (it was reported at the first
    record's line of the dataset); a record's error names its line of the file, blank
    lines counted (it counted records)."""
    data, dom = setup(tmp_path)
    out = tmp_path / "out.jsonl"
    broken = tmp_path / "broken.pddl"
    broken.write_text(DOMAIN.rstrip()[:-1])
    proc = run("label", "model", data, "--human-domain", str(broken), "--task", "visited=V",
               "--out", str(out))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert proc.stderr.startswith(f"error: {broken}: cannot parse domain file")
    (rec,) = read_dataset(data)
    rec.plan = ["(move l1 l3)", *PLAN[1:]]
    write_dataset(tmp_path / "in.jsonl", [rec])
    Path(data).write_text("\n" + Path(data).read_text())
    proc = run("label", "model", data, "--human-domain", dom, "--task", "visited=V",
               "--out", str(out))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert proc.stderr.startswith(f"error: {data}:2: record 'r0': step 1")
    for limit in ("nan", "inf"):
        proc = run("label", "model", data, "--human-domain", dom, "--task", "visited=V",
                   "--fd-time-limit", limit, "--out", str(out))
        assert proc.returncode == 2 and proc.stderr.count("\n") == 1
        assert "--fd-time-limit must be a positive number of seconds" in proc.stderr
    assert not out.exists()
