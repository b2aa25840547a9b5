"""A person labels a whole plan through the page in headless Chromium (Playwright); the
export holds exactly those labels. Needs Debian's chromium (scripts/install-browser.sh)."""

from __future__ import annotations

from pathlib import Path

import pytest

from explicable.labelling.export import export_records
from explicable.labelling.storage import Storage
from explicable.labels.pairs import START, pair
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
    with thread_server(data, db) as url, sync_api.sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(CHROMIUM), args=ARGS)
        page = browser.new_page(viewport={"width": 1200, "height": 820})
        page.on("pageerror", lambda e: problems.append(str(e)))
        page.goto(url + "/")
        page.fill("#name", "Grace <b>H</b>")
        page.click("text=Start")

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
        keys("Enter")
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
        assert "markup" in page.text_content("#step-title")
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

    got = [r for r in export_records(Storage(db)) if r.extra["plan_id"] == "p1"]
    assert len(got) == 1
    assert got[0].score == 8 and got[0].extra["annotator"] == "Grace <b>H</b>"
    assert got[0].labels == [
        pair(START, "COLLECT"), pair("COLLECT", "COLLECT"), pair("COLLECT", "STORE"),
        pair("STORE", "STORE"), pair("STORE", "OBSERVE"), pair(), pair("OBSERVE", "OBSERVE"),
        pair(["OBSERVE", "COLLECT"], "OBSERVE"), pair("OBSERVE", ()),
    ]
