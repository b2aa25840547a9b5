"""A person labels a whole plan through the page in headless Chromium (Playwright); the
export holds exactly those labels. Needs Debian's chromium (scripts/install-browser.sh)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from explicable.labelling.export import export_records
from explicable.labelling.storage import Storage
from explicable.labels.pairs import START, pair
from explicable.labels.records import read_dataset
from test_labelling_support import (
    BASE_PLAN,
    MARKUP_RECORD,
    rover_record,
    thread_server,
    write_dataset,
)

CHROMIUM = Path("/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]

pytestmark = [
    pytest.mark.browser,
    pytest.mark.slow,
    pytest.mark.skipif(not CHROMIUM.exists(),
                       reason="needs Debian's chromium at /usr/bin/chromium "
                              "(run scripts/install-browser.sh)"),
]


def test_label_a_whole_plan_in_the_browser(tmp_path):
    sync_api = pytest.importorskip("playwright.sync_api")
    data = write_dataset(tmp_path / "d.jsonl", [rover_record("p1"), MARKUP_RECORD])
    db = tmp_path / "b.sqlite"
    problems: list[str] = []
    from test_labelling_support import write_study

    study = write_study(tmp_path / "study.toml")
    with thread_server(data, db, study) as url, sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 820}, bypass_csp=True)
        page.on("pageerror", lambda e: problems.append(str(e)))
        page.goto(url + "/")
        page.fill("#name", "Grace <b>H</b>")
        page.check("#agree")
        page.click("#join-submit")
        page.click("#real-start")

        def at(step: int, n: int = len(BASE_PLAN)) -> None:
            title = "the start" if step == 0 else f"step {step} of {n}"
            page.wait_for_function("t => document.querySelector('#step-title').textContent"
                                   ".endsWith(t)", arg=title)

        def keys(*names: str) -> None:
            for k in names:
                page.keyboard.press(k)

        at(0)
        assert page.is_hidden("#current-set")           # a_0: only the next task is asked
        page.screenshot(path=str(tmp_path / "start.png"))
        keys("Shift+Digit1", "Enter")                                   # next COLLECT
        at(1)
        assert page.text_content("#new-action") == "(navigate l0 l1)"
        assert page.locator("#actions li").all_text_contents() == ["(navigate l0 l1)"]
        keys("Digit1", "Shift+Digit1", "Enter")                         # COLLECT / COLLECT
        at(2)
        page.check("#current-1")                                       # clicks: COLLECT
        page.check("#next-2")                                          # / STORE
        page.click("#submit")
        at(3)
        keys("Digit2", "Shift+Digit2", "Enter")                         # STORE / STORE
        at(4)
        keys("Digit2", "Shift+Digit3", "Enter")                         # STORE / OBSERVE
        at(5)
        # nothing chosen: the page asks for an answer, nothing is sent
        keys("Enter")
        assert "Pick the task" in page.text_content("#message")
        keys("Digit0", "Shift+Digit0", "Enter")                         # can't explain / tell
        at(6)
        keys("Backspace")                                              # review step 5
        at(5)
        assert page.is_checked("#current-0") and page.is_checked("#next-0")
        assert page.is_disabled("#current-0")                          # locked: step 6 seen
        keys("Enter")                                                  # back to the current
        at(6)
        keys("Digit3", "Shift+Digit3", "Enter")                         # OBSERVE / OBSERVE
        at(7)
        keys("Digit3", "Digit1", "Shift+Digit3", "Enter")               # OBSERVE+COLLECT
        at(8)
        # "can't explain" and a task exclude each other
        keys("Digit0", "Digit3")
        assert not page.is_checked("#current-0") and page.is_checked("#current-3")
        page.screenshot(path=str(tmp_path / "step8.png"))
        keys("Shift+Digit0", "Enter")                                   # OBSERVE / nothing
        page.wait_for_selector("#score:not([hidden])")
        assert page.locator("#all-actions li").all_text_contents() == BASE_PLAN
        keys("Digit8", "Enter")
        at(0)                                                          # the markup plan
        keys("Shift+Digit1", "Enter")
        at(1, n=2)
        assert page.text_content("#new-action") == "(<b>bold</b> x)"
        assert page.locator("#actions b, #new-action b, #goal i").count() == 0
        assert page.locator("#goal li").all_text_contents() == ["(<i>goal</i>)"]
        assert "Grace <b>H</b>" in page.text_content("#who")
        assert page.evaluate("window.pwned") is None
        # the progress bar moved
        assert "1 of 2 plans done" in page.text_content("#progress-text")
        page.screenshot(path=str(tmp_path / "markup.png"))
        browser.close()
    assert not problems, problems

    got = [r for r in export_records(Storage(db, writable=False)) if r.extra["plan_id"] == "p1"]
    assert len(got) == 1
    assert got[0].score == 8 and got[0].extra["annotator"] == "P001"
    assert got[0].labels == [
        pair(START, "COLLECT"), pair("COLLECT", "COLLECT"), pair("COLLECT", "STORE"),
        pair("STORE", "STORE"), pair("STORE", "OBSERVE"), pair(), pair("OBSERVE", "OBSERVE"),
        pair(["OBSERVE", "COLLECT"], "OBSERVE"), pair("OBSERVE", ()),
    ]


STUDY = """
title = "Rover study"
seed = 3
[pages]
consent = "## Information\\n\\nYou will label **robot plans**. <script>window.pwned=1</script>"
debrief = "## Debrief\\n\\nThe study is about *explicable* plans."
[tasks]
COLLECT = "bring a resource to a storage"
STORE = "put the resource into the storage"
OBSERVE = "take a picture of a cell"
[actions]
navigate = "drive from {from} to {to}"
load = "pick up the resource at {l}"
[goals]
stored = "a resource is stored at {l}"
[participants]
ask_name = false
[practice]
dataset = "practice.jsonl"
[[attention]]
plan = "p2"
step = 1
current = ["COLLECT"]
instruction = "Attention check: tick COLLECT for this action."
[completion]
code = "C0DE42"
"""


def test_a_participant_and_an_admin_walk_through_a_study(tmp_path):
    """Consent, practice (unrecorded), two plans with an attention check, the completion
    code; then the admin sees the progress and downloads the export, which `train` reads."""
    sync_api = pytest.importorskip("playwright.sync_api")
    from test_labelling_support import EXE, write_study

    data = write_dataset(tmp_path / "d.jsonl", [rover_record("p1"), rover_record("p2")])
    write_dataset(tmp_path / "practice.jsonl", [rover_record("practice", BASE_PLAN[:2])])
    study = write_study(tmp_path / "study.toml", STUDY)
    db = tmp_path / "w.sqlite"
    apps: list = []
    problems: list[str] = []
    with thread_server(data, db, study, apps) as url, sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 860}, accept_downloads=True,
                                bypass_csp=True)
        page.on("pageerror", lambda e: problems.append(str(e)))
        page.goto(url + "/?PROLIFIC_PID=abc123&STUDY_ID=s1&other=x")
        page.wait_for_selector("#intro:not([hidden])")
        assert "robot plans" in page.text_content("#consent")
        assert page.locator("#consent strong").count() == 1
        assert page.locator("#consent script").count() == 0
        assert "minute" in page.text_content("#estimate")
        assert page.is_hidden("#name-row")
        page.screenshot(path=str(tmp_path / "consent.png"))
        page.click("#join-submit")                                   # not agreed yet
        assert "agree" in page.text_content("#message")
        page.check("#agree")
        page.click("#join-submit")
        page.wait_for_selector("#instructions:not([hidden])")
        assert "bring a resource to a storage" in page.text_content("#task-words")
        page.screenshot(path=str(tmp_path / "instructions.png"))
        page.click("#practice-start")
        page.wait_for_selector("#practice-banner:not([hidden])")
        page.keyboard.press("Shift+Digit1")
        page.keyboard.press("Enter")
        page.wait_for_function("document.querySelector('#new-action-text').textContent"
                               " === 'drive from l0 to l1'")
        page.screenshot(path=str(tmp_path / "practice.png"))
        for _ in range(2):
            page.keyboard.press("Digit1")
            page.keyboard.press("Shift+Digit1")
            page.keyboard.press("Enter")
        page.wait_for_selector("#score:not([hidden])")
        page.keyboard.press("Digit5")
        page.keyboard.press("Enter")
        page.wait_for_selector("#practice-done:not([hidden])")
        assert Storage(db, writable=False).answer_count() == 0      # practice not recorded
        page.click("#practice-continue")

        seen = []
        for _ in range(2):
            page.wait_for_selector("#step:not([hidden])")
            page.wait_for_function("document.querySelector('#step-title').textContent"
                                   ".endsWith('the start')")
            title = page.text_content("#step-title")
            rid = "p2" if page.evaluate("document.querySelector('#instruction').hidden") \
                is False else None
            page.keyboard.press("Shift+Digit1")
            page.keyboard.press("Enter")
            for step in range(1, len(BASE_PLAN) + 1):
                page.wait_for_function("t => document.querySelector('#step-title')"
                                       ".textContent.endsWith(t)",
                                       arg=f"step {step} of {len(BASE_PLAN)}")
                instruction = page.evaluate("document.querySelector('#instruction').hidden"
                                            " ? '' : document.querySelector('#instruction')"
                                            ".textContent")
                if instruction:
                    rid = "p2"
                    assert "Attention check" in instruction
                    page.screenshot(path=str(tmp_path / "attention.png"))
                if step == 2:
                    desc = page.get_attribute("#after svg", "aria-label")
                    assert "The rover is at l1, carrying a resource." in desc
                    assert "no longer: (resource-at l1)" in page.text_content("#changes")
                page.keyboard.press("Digit1")
                page.keyboard.press("Shift+Digit1")
                page.keyboard.press("Enter")
            page.wait_for_selector("#score:not([hidden])")
            # the way back from the score page: the last step, still open
            page.click("#score-back")
            page.wait_for_selector("#review-banner:not([hidden])")
            assert "may still change" in page.text_content("#review-banner")
            page.keyboard.press("Backspace")                          # an earlier one: locked
            page.wait_for_function("document.querySelector('#review-banner').textContent"
                                   ".includes('kept as it was')")
            assert page.is_disabled("#current-1")
            page.click("#submit")                                     # back to the current
            page.wait_for_selector("#score:not([hidden])")
            page.keyboard.press("Digit7")
            page.keyboard.press("Enter")
            seen.append((title, rid))
        page.wait_for_selector("#done:not([hidden])")
        assert page.text_content("#completion-code") == "C0DE42"
        assert "explicable" in page.text_content("#debrief")
        page.screenshot(path=str(tmp_path / "done.png"))

        # the admin
        admin = browser.new_page(viewport={"width": 1300, "height": 800}, accept_downloads=True,
                                bypass_csp=True)
        admin.on("pageerror", lambda e: problems.append(str(e)))
        admin.goto(url + "/admin#" + apps[0].state.admin_token)
        admin.wait_for_selector("#people tbody tr")
        row = admin.locator("#people tbody tr").first
        assert "PROLIFIC_PID=abc123 STUDY_ID=s1" in row.text_content()
        assert "other" not in row.text_content()
        assert "2/2" in row.text_content() and "1/1" in row.text_content()   # attention
        assert admin.locator("#plans tbody tr").count() == 2
        admin.screenshot(path=str(tmp_path / "admin.png"))
        with admin.expect_download() as dl:
            admin.click("#download")
        exported = tmp_path / "labels.jsonl"
        dl.value.save_as(str(exported))
        browser.close()
    assert not problems, problems
    assert [r for _, r in seen].count("p2") == 1
    recs = read_dataset(exported)
    assert sorted(r.extra["plan_id"] for r in recs) == ["p1", "p2"]
    assert all(r.score == 7 and r.source == "human:P001" for r in recs)
    assert all(r.labels[1] == pair("COLLECT", "COLLECT") for r in recs)
    assert all(len(r.extra["step_seconds"]) == len(BASE_PLAN) + 1 for r in recs)
    assert "parameters" not in recs[0].extra and "name" not in recs[0].extra
    model = tmp_path / "m.crf"
    res = subprocess.run([str(EXE), "train", str(exported), "--out", str(model)],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    assert model.exists()


def test_the_small_faults_of_the_page(tmp_path):
    """Blocks picture holds the hand; no key hints past 9 tasks; "(none yet)" is not
    numbered; a stopped server gives a plain message; log-out leaves a fresh page."""
    sync_api = pytest.importorskip("playwright.sync_api")
    tasks = [f"T{i}" for i in range(1, 12)]
    from test_labelling_support import blocks_record

    blocks = blocks_record("b", tasks)
    data = write_dataset(tmp_path / "b.jsonl", [blocks])
    problems: list[str] = []
    with sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 820}, bypass_csp=True)
        page.on("pageerror", lambda e: problems.append(str(e)))
        with thread_server(data, tmp_path / "b.sqlite") as url:
            page.goto(url + "/")
            page.fill("#name", "Ada")
            page.check("#agree")
            page.click("#join-submit")
            page.click("#real-start")
            page.wait_for_selector("#step:not([hidden])")
            assert page.is_visible("#no-actions") and page.is_hidden("#actions")
            assert page.locator("#next-options kbd").count() == 10      # 1-9 and 0
            page.keyboard.press("Shift+Digit1")
            page.keyboard.press("Enter")
            page.wait_for_function("document.querySelector('#step-title').textContent"
                                   ".endsWith('step 1 of 2')")
            # every part of the blocks picture, the hand's label too, lies inside it
            inside = page.evaluate("""() => [...document.querySelectorAll('#after svg')].every(s => {
                const w = s.width.baseVal.value;
                return [...s.querySelectorAll('*')].every(e => { const b = e.getBBox();
                  return b.x >= 0 && b.x + b.width <= w; }); })""")
            assert inside
            assert "The hand holds a." in page.get_attribute("#after svg", "aria-label")
            page.screenshot(path=str(tmp_path / "blocks.png"))
            page.click("#logout")
            page.wait_for_selector("#bye:not([hidden])")
            resume = page.get_attribute("#resume-link", "href")
        # the server is gone: a plain message, not "Failed to fetch"
        page.goto("about:blank")
        with thread_server(data, tmp_path / "b.sqlite") as url2:
            page.goto(url2 + "/")
            page.wait_for_selector("#intro:not([hidden])")             # logged out: fresh
            page.goto("about:blank")
            page.goto(url2 + "/" + resume[resume.index("#"):])
            page.wait_for_selector("#step:not([hidden])")              # the link resumes
            page.evaluate("window.stop()")
        page.keyboard.press("Digit1")
        page.keyboard.press("Shift+Digit1")
        page.keyboard.press("Enter")
        page.wait_for_selector("#message:not([hidden])")
        assert "Cannot reach the study server" in page.text_content("#message")
        browser.close()
    assert not problems, problems
