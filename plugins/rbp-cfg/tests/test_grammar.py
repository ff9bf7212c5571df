"""The Baby Language grammar: what parses, into which tree, and the errors for what does not."""

import pytest

from rbp_cfg.parsing import parse
from rbplatform.translate import TranslationError


def shape(tree) -> str:
    """The rule names of a parse tree, bracketed: ``single(one(go_to(descr_not_door)))``."""
    kids = [shape(c) for c in tree.children if hasattr(c, "data") and c.data not in ("article", "color")]
    return f"{tree.data}({', '.join(kids)})" if kids else str(tree.data)


@pytest.mark.parametrize(
    ("sentence", "expected"),
    [
        ("go to the red ball", "start(single(one(go_to(descr_not_door))))"),
        ("go to a door", "start(single(one(go_to(descr_door))))"),
        ("pick up the red object", "start(single(one(pick_up(descr_not_door))))"),
        ("open the door in front of you", "start(single(one(open(descr_door(in_front)))))"),
        ("open a door behind you", "start(single(one(open(descr_door(behind)))))"),
        ("go to the blue key on your left", "start(single(one(go_to(descr_not_door(on_your)))))"),
        (
            "put the grey key next to the green box on your right",
            "start(single(one(put_next_to(descr_not_door, descr_not_door(on_your)))))",
        ),
        (
            "go to a key and open the red door",
            "start(single(both(go_to(descr_not_door), open(descr_door))))",
        ),
        (
            "open the purple door, then open the red door",
            "start(before(one(open(descr_door)), one(open(descr_door))))",
        ),
        (
            "put the red box next to a grey door and open a purple door "
            "after you pick up a key and go to the yellow box",
            "start(after(both(put_next_to(descr_not_door, descr_door), open(descr_door)), "
            "both(pick_up(descr_not_door), go_to(descr_not_door))))",
        ),
    ],
)
def test_parse_tree_shapes(sentence, expected):
    assert shape(parse(sentence)) == expected


def test_case_and_spacing_do_not_matter():
    assert shape(parse("Go  To The RED ball ,then open a door")) == shape(
        parse("go to the red ball, then open a door")
    )


def errors(sentence: str) -> TranslationError:
    with pytest.raises(TranslationError) as info:
        parse(sentence)
    return info.value


@pytest.mark.parametrize(
    ("sentence", "span", "reason"),
    [
        (
            "fetch the ball",
            (0, 5),
            "'fetch' is not a word of the Baby Language; expected 'go to', 'open', 'pick up' or 'put'",
        ),
        ("pick up the red door", (16, 20), "'door' does not fit here; expected ball, box, key, object"),
        ("open the red ball", (13, 17), "'ball' does not fit here; expected door"),
        (
            "go to the redball",
            (10, 17),
            "'redball' is not a word of the Baby Language; expected "
            "a colour (red, green, blue, purple, yellow, grey), ball, box, key, object or door",
        ),
        (
            "go to a ball and open a door and open a door",
            (29, 32),
            "'and' does not fit here; expected ', then', 'after you' or the end of the sentence",
        ),
        (
            "go to a ball then open a door",
            (13, 17),
            "'then' does not fit here; expected ', then', 'after you', "
            "'and', 'behind you', 'in front of you', 'on your left/right' or the end of the sentence",
        ),
        (
            "go to the",
            (9, 9),  # the empty span at the end of the text
            "the sentence ends too early: expected a colour (red, green, blue, purple, yellow, "
            "grey), ball, box, key, object or door",
        ),
        (
            "go to the ball.",
            (14, 15),
            "'.' is not a word of the Baby Language; expected ', then', 'after you', "
            "'and', 'behind you', 'in front of you', 'on your left/right' or the end of the sentence",
        ),
    ],
)
def test_errors_name_the_first_word_that_does_not_fit(sentence, span, reason):
    exc = errors(sentence)
    assert exc.span == span
    assert exc.reason == reason


def test_error_message_has_column_and_caret():
    assert str(errors("pick up the red door")) == (
        "'door' does not fit here; expected ball, box, key, object (column 17, 'door')\n"
        "  pick up the red door\n"
        "                  ^^^^"
    )
    assert str(errors("go to the")).endswith("(column 10, at the end)\n  go to the\n           ^")


def test_empty_sentence():
    assert errors("   ").reason == "the sentence is empty"
