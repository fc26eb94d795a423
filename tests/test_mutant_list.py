"""The mutant list (tests/mutants.py) stays runnable: a refactor that moves a mutant's text would otherwise leave a
mutant that changes nothing and "survives" only when somebody runs the list by hand."""

from __future__ import annotations

from pathlib import Path

import pytest

import mutants

ROOT = Path(__file__).resolve().parent.parent


def test_every_mutant_text_occurs_exactly_once_and_its_first_tests_exist():
    ids = [x.id for x in mutants.MUTANTS]
    assert len(ids) == len(set(ids)), "mutant ids must be unique"
    wrong = []
    for x in mutants.MUTANTS:
        for file, old, new in x.edits:
            count = (mutants.PACKAGE / file).read_text(encoding="utf-8").count(old)
            if count != 1 or old == new:
                wrong.append(f"{x.id}: {file} holds its text {count} times")
        wrong += [f"{x.id}: no test file {t}" for t in x.first if not (ROOT / t.split("::")[0]).is_file()]
    assert not wrong, "\n".join(wrong)


def test_every_mutated_source_compiles():
    # a mutant that deletes a line inside a block indented deeper than its text (qa12 moved estimate.py's loop
    # into a `with`) left the rest of that line's indentation: an IndentationError that stopped the whole run
    sources = mutants.Sources()
    wrong = []
    for x in mutants.MUTANTS:
        try:
            sources.mutated(x)
        except SyntaxError as exc:
            wrong.append(f"{x.id}: {exc.msg} in {Path(exc.filename).name}:{exc.lineno}")
        except ValueError as exc:  # its text is not there once (the test above names it too)
            wrong.append(str(exc))
    assert not wrong, "\n".join(wrong)


def test_an_unknown_only_id_is_refused_before_any_run(capsys):
    with pytest.raises(SystemExit) as exit_:
        mutants.main(["--only", "energy-factor,moment-sign"])
    assert exit_.value.code == 2
    assert "no mutant named energy-factor,moment-sign (ids are separated by spaces" in capsys.readouterr().err
