"""Generation progress: one line per generation in a terminal, plain summaries when redirected."""

import io
import re

from rig.commands.progress import GenerationProgress, duration


class Terminal(io.StringIO):
    def isatty(self):
        return True


def screen(text: str) -> list[str]:
    """What a terminal shows after ``text``: carriage return + erase-line rewrite the line."""
    lines = []
    for raw in text.split("\n"):
        lines.append(raw.split("\r\033[K")[-1])
    return [ln for ln in lines if ln]


def run(stream, capsys, gens=3):
    shown = GenerationProgress(0, gens, stream=stream)
    for g in range(gens):
        shown.begin(g)
        for k in range(1, 11):
            shown.tick(k / 10)
        shown.end(f"gen {g} ({g + 1}/{gens}) done{{left}}")
    return capsys.readouterr().out


def test_in_a_terminal_each_generation_leaves_one_line_after_its_in_place_progress(capsys):
    term = Terminal()
    out = run(term, capsys)
    drawn = term.getvalue()
    assert drawn.count("\r\033[K") > 3 * 10 and "\n" not in drawn      # redrawn in place, never a new line
    assert re.search(r"gen 1 \(2/3\) \[#+-*\] +\d+%  about \d+ s left", drawn)
    assert screen(drawn) == []                                           # the last draw was erased
    assert out.splitlines() == ["gen 0 (1/3) done, 0 s left", "gen 1 (2/3) done, 0 s left", "gen 2 (3/3) done"]


def test_redirected_nothing_is_drawn_and_each_generation_prints_one_plain_line(capsys):
    log = io.StringIO()
    out = run(log, capsys)
    assert log.getvalue() == ""
    assert len(out.splitlines()) == 3 and all(re.fullmatch(r"gen \d \(\d/3\) done(, 0 s left)?", ln)
                                              for ln in out.splitlines())


def test_durations_read_as_a_person_says_them():
    assert [duration(s) for s in (8.4, 245, 7980)] == ["8 s", "4 min 05 s", "2 h 13 min"]
