"""``rbp translate``: one sentence as text or JSON, and a stream of sentences as JSON lines."""

import io
import json
import subprocess
import sys

from rbplatform import plugins
from rbplatform.cli import main
from rbplatform.logic import parse

BABYAI = ("--fluents", "babyai")


def test_one_sentence_as_text(capsys):
    assert main(["translate", "go to the red ball, then pick up a key", "--translator", "cfg", *BABYAI]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"formula: {parse('F (at_red_ball & F picked_up_key)')}"
    assert out[1] == "atoms: at_red_ball, picked_up_key"
    assert out[2] == "derivation:"
    assert out[3].startswith("  Sent -> before 'go to the red ball, then pick up a key' ⇒ ")


def test_one_sentence_as_json(capsys):
    assert main(["translate", "open a door", "--translator", "cfg", *BABYAI, "--format", "json"]) == 0
    row = json.loads(capsys.readouterr().out)
    assert row["text"] == "open a door" and row["translator"] == "cfg"
    assert parse(row["formula"]) is parse("F opened_door")
    assert row["atoms"] == ["opened_door"]
    assert row["readings"] == [{"formula": row["formula"], "score": 1.0}]


def test_text_form_lists_every_reading():
    from rbplatform.cli.translate import render_text
    from rbplatform.translate import Reading, Translation

    f, g = parse("F a & F b"), parse("F (a & F b)")
    t = Translation("do a and b", (Reading(f, 0.6, ("step 1", "step 2")), Reading(g, 0.4)), "demo")
    assert render_text(t).splitlines() == [
        f"formula: {f}",
        "atoms: a, b",
        "readings (2):",
        f"  0.600  {f}",
        f"  0.400  {g}",
        "derivation:",
        "  step 1",
        "  step 2",
    ]


def test_a_bad_sentence_is_a_one_screen_error(capsys):
    assert main(["translate", "pick up the red door", "--translator", "cfg", *BABYAI]) == 2
    err = capsys.readouterr().err
    assert err == (
        "rbp translate: error: 'door' does not fit here; expected ball, box, key, object "
        "(column 17, 'door')\n"
        "  pick up the red door\n"
        "                  ^^^^\n"
    )


def test_unknown_translator_is_named(capsys):
    assert main(["translate", "go to a box", "--translator", "cgf", *BABYAI]) == 2
    assert (
        "no plugin named 'cgf' in group 'rbplatform.translators'; did you mean 'cfg'?"
        in capsys.readouterr().err
    )


def test_vocabulary_file(tmp_path, capsys):
    vocab = tmp_path / "vocab.json"
    vocab.write_text(json.dumps({"goal": ["at red ball"], "got_key": "picked up key"}))
    args = [
        "translate",
        "pick up a key, then go to the red ball",
        "--translator",
        "cfg",
        "--vocabulary",
        str(vocab),
    ]
    assert main([*args, "--format", "json"]) == 0
    assert parse(json.loads(capsys.readouterr().out)["formula"]) is parse("F (got_key & F goal)")
    assert main(["translate", "go to a box", "--translator", "cfg", "--vocabulary", str(vocab)]) == 2
    assert f"{vocab} has no proposition 'at_box' for 'go to a box'" in capsys.readouterr().err


def test_stream_from_stdin_goes_on_after_a_failure(monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdin", io.StringIO("go to a box\n\nfetch it\nopen the door on your left\n"))
    assert main(["translate", "-", "--translator", "cfg", *BABYAI]) == 1  # one sentence failed
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["text"] for r in rows] == ["go to a box", "fetch it", "open the door on your left"]
    assert parse(rows[0]["formula"]) is parse("F at_box")
    assert rows[1] == {
        "text": "fetch it",
        "error": "'fetch' is not a word of the Baby Language; expected 'go to', 'open', 'pick up' or 'put' "
        "(column 1, 'fetch')\n  fetch it\n  ^^^^^",
    }
    assert parse(rows[2]["formula"]) is parse("F opened_door_left")


def test_stream_through_a_real_pipe():
    """The installed command, as a script would use it (one process for many sentences)."""
    proc = subprocess.run(
        [sys.executable, "-m", "rbplatform.cli", "translate", "-", "--translator", "cfg", *BABYAI],
        input="go to a key and open a door\npick up\n",
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 1 and proc.stderr == ""  # a sentence failed: status 1, as rbp compile -
    rows = [json.loads(line) for line in proc.stdout.splitlines()]
    assert parse(rows[0]["formula"]) is parse("F at_key & F opened_door")
    assert rows[1]["text"] == "pick up" and rows[1]["error"].startswith("the sentence ends too early")


def test_the_domain_must_be_named_when_several_fluents_plugins_are_installed(capsys):
    installed = plugins.names("fluents")
    assert {"babyai", "corridor"} <= set(installed)  # the built-in and the template plugin at least
    assert main(["translate", "go to a box", "--translator", "cfg"]) == 2
    assert capsys.readouterr().err == (
        f"rbp translate: error: several fluents plugins are installed ({', '.join(installed)}): "
        "name the domain with --fluents NAME or --vocabulary FILE\n"
    )


def test_an_installed_fluents_plugins_vocabulary(capsys):
    """The template plugin's corridor: its own propositions and English names, through the registry."""
    args = ["translate", "visit the red cell, then the end", "--translator", "sequence", "--format", "json"]
    assert main([*args, "--fluents", "corridor"]) == 0
    assert parse(json.loads(capsys.readouterr().out)["formula"]) is parse("F(at_red & F at_end)")
