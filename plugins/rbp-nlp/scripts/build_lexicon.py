"""Rebuild ``rbp_nlp/data/lexicon.json`` from VerbNet 3.4 (XML) and WordNet 3.0 (Debian's dict files).

The translator ships the small derived table, not the sources: a user's machine needs neither. Run:

    python plugins/rbp-nlp/scripts/build_lexicon.py \
        --verbnet ../shared/data/nlp/verbnet3.4 --wordnet /usr/share/wordnet

(``apt-get install wordnet-base`` provides /usr/share/wordnet.) What it derives:

* ``verbs``: for each verb lemma of the VerbNet classes listed in ``CONCEPTS`` (and the WordNet synonyms of
  those classes' seed senses), the concept it expresses, its VerbNet class, and the thematic role its direct
  object fills in that class's ``NP V NP`` frame (``enter`` -> Destination, ``cross`` -> Trajectory).
* ``nouns``: WordNet noun senses (artifacts, locations, objects, shapes, ...), each lemma with the ids of its
  first senses, and each of those synsets with its hypernyms three levels up — for synonym and "is a" matching
  when grounding noun phrases ("crate" ~ "box", "area" ~ "room").
* ``adjectives``: WordNet synonyms of colour adjectives ("gray" ~ "grey").
"""

from __future__ import annotations

import argparse
import json
import re
import xml.etree.ElementTree as ET
from collections import defaultdict
from pathlib import Path

# concept -> VerbNet classes whose members express it (subclasses included unless listed on their own).
# The concepts are the translator's verb meanings; see rbp_nlp/frames.py.
CONCEPTS: dict[str, tuple[str, ...]] = {
    "go": ("escape-51.1", "reach-51.8", "run-51.3.2", "nonvehicle-51.4.2", "vehicle-51.4.1", "chase-51.6"),
    "leave": ("escape-51.1-1-1", "leave-51.2"),
    "get": ("get-13.5.1", "obtain-13.5.2", "steal-10.5", "hold-15.1-1"),
    "put": ("put-9.1", "put_spatial-9.2", "funnel-9.3", "put_direction-9.4"),
    "carry": ("carry-11.4", "bring-11.3", "slide-11.2", "push-12", "roll-51.3.1"),
    "keep": ("keep-15.2",),
    "avoid": ("avoid-52",),
    "stay": ("exist-47.1", "lodge-46"),
    "continue": ("continue-55.3", "begin-55.1"),
    "open": ("other_cos-45.4",),
    "find": ("discover-84", "search-35.2", "rummage-35.5"),
}
# Broad classes of which only these members carry the concept.
ONLY = {
    "open": {"open", "unlock", "unbolt", "unlatch", "unfasten"},
    "find": {"find", "search", "look", "locate", "see", "scout", "seek"},
}
# Members of a broad class that do not carry the concept in instructions (a dictionary of exceptions,
# each of which VerbNet lists for a sense irrelevant here).
EXCLUDE = {
    "go": {
        "cut",
        "fall",
        "plunge",
        "tumble",
        "rise",
        "recede",
        "file",
        "hit",
        "make",
        "breast",
        "bolt",
        "emigrate",
        "retreat",
        "withdraw",
        "skedaddle",
        "vamoose",
        "decamp",
        "continue",
    },
    "get": {
        "book",
        "buy",
        "call",
        "charter",
        "choose",
        "hire",
        "lease",
        "order",
        "phone",
        "rent",
        "reserve",
        "win",
        "reach",
        "make",
        "accept",
        "accrue",
        "inherit",
        "borrow",
        "source",
        "subselect",
        "find",
        "select",
        "attain",
        "receive",
    },
    "put": {
        "open",
        "fly",
        "stand",
        "sit",
        "swing",
        "project",
        "bend",
        "drive",
        "back",
        "elevate",
        "raise",
        "hoist",
        "lift",
        "heel",
        "recline",
        "rest",
        "droop",
        "slope",
        "sprawl",
        "tilt",
        "flop",
    },
    "carry": {
        "run",
        "draw",
        "turn",
        "revolve",
        "rotate",
        "spin",
        "twist",
        "twirl",
        "whirl",
        "wind",
        "coil",
        "undulate",
        "spiral",
        "soar",
        "float",
        "bounce",
        "drift",
        "snake",
        "glide",
        "nose",
    },
    "keep": {"leave"},
    "stay": {
        "be",
        "extend",
        "flourish",
        "languish",
        "loom",
        "prosper",
        "thrive",
        "tower",
        "vegetate",
        "predominate",
        "prevail",
        "hold",
        "exist",
        "coexist",
        "persist",
        "persevere",
        "sleep_over",
        "shack_up",
        "squat",
        "guest",
        "stand",
        "shelter",
        "linger",
        "lurk",
        "stop",
    },
}
# Verb senses (WordNet sense keys) whose synsets, and direct hyponyms for travel, add members.
WORDNET_SEEDS = {
    "go": [
        "travel%2:38:00",
        "return%2:38:00",
        "follow%2:38:00",
        "progress%2:38:00",
        "go%2:38:00",
        "move%2:38:03",
        "head%2:38:00",
        "proceed%2:38:00",
        "enter%2:38:00",
        "visit%2:38:00",
        "approach%2:38:00",
        "navigate%2:38:02",
    ],
    "get": ["pick_up%2:35:01", "grab%2:35:00", "grab%2:40:00", "collect%2:35:00"],
    "put": ["put%2:35:00"],
    "carry": ["push%2:38:00", "transport%2:38:00", "transport%2:35:00"],
    "keep": ["keep%2:40:00"],
    "avoid": ["avoid%2:32:00"],
    "stay": ["stay%2:38:00", "remain%2:42:03"],
    "leave": ["exit%2:38:00", "leave%2:38:01"],
    "open": ["open%2:35:00", "unlock%2:35:00"],
    "find": ["find%2:39:02", "locate%2:40:00"],
}
# Senses neither resource lists for these verbs in route instructions ("use the red room to get there").
MANUAL = {
    "use": ("go", "Trajectory"),
    "pass_through": ("go", "Trajectory"),
    "go_through": ("go", "Trajectory"),
    "end": ("go", "Destination"),  # "end at the green room", "end up in the blue room"
    "end_up": ("go", "Destination"),
    "arrive": ("go", "Destination"),
    "finish": ("go", "Destination"),
    "stop": ("go", "Destination"),
    "lead": ("go", "Destination"),  # "the room which leads to the green room"
}
NOUN_LEXFILES = {"03", "05", "06", "07", "08", "09", "14", "15", "17", "20", "23", "25", "27"}  # noun.* ids
COLOURS = (
    "red",
    "green",
    "blue",
    "purple",
    "yellow",
    "grey",
    "gray",
    "orange",
    "pink",
    "white",
    "black",
    "brown",
    "violet",
)


def verbnet_classes(root: Path) -> dict[str, dict]:
    """Every VerbNet class and subclass: members and the role of the object in its ``NP V NP`` frame."""
    classes: dict[str, dict] = {}

    def object_role(el: ET.Element) -> str | None:
        for frame in el.iter("FRAME"):
            syntax = [c for c in frame.find("SYNTAX") if c.tag in ("NP", "VERB", "PREP", "LEX", "ADV", "ADJ")]
            if [c.tag for c in syntax] == ["NP", "VERB", "NP"]:
                return syntax[2].get("value")
        return None

    def walk(el: ET.Element, inherited: str | None) -> None:
        role = object_role(el.find("FRAMES")) if el.find("FRAMES") is not None else None
        role = role or inherited
        members = [m.get("name") for m in (el.find("MEMBERS") or [])]
        classes[el.get("ID")] = {
            "members": members,
            "object_role": role,
            "subclasses": [s.get("ID") for s in (el.find("SUBCLASSES") or [])],
        }
        for sub in el.find("SUBCLASSES") or []:
            walk(sub, role)

    for path in sorted(root.glob("*.xml")):
        walk(ET.parse(path).getroot(), None)
    return classes


def expand(classes: dict[str, dict], cid: str) -> list[str]:
    out = [cid]
    for sub in classes[cid]["subclasses"]:
        out += expand(classes, sub)
    return out


class WordNet:
    """Just enough of WordNet's dict files: synsets with lemmas, lexfile and hypernyms; sense keys."""

    def __init__(self, root: Path):
        self.synsets: dict[str, dict] = {}
        for pos in ("noun", "verb", "adj"):
            for line in (root / f"data.{pos}").read_text(encoding="latin-1").splitlines():
                if line.startswith("  "):
                    continue
                head, _, gloss = line.partition(" | ")
                fields = head.split()
                offset, lexfile, ss_type, n = fields[0], fields[1], fields[2], int(fields[3], 16)
                lemmas = [re.sub(r"\(.*\)$", "", fields[4 + 2 * i]).lower() for i in range(n)]
                k = 4 + 2 * n
                p_cnt = int(fields[k])
                ptrs = [fields[k + 1 + 4 * j : k + 5 + 4 * j] for j in range(p_cnt)]
                sid = f"{pos[0]}{offset}"
                self.synsets[sid] = {
                    "lemmas": lemmas,
                    "lexfile": lexfile,
                    "type": ss_type,
                    "hyper": [f"{pos[0]}{p[1]}" for p in ptrs if p[0] in ("@", "@i")],
                    "hypo": [f"{pos[0]}{p[1]}" for p in ptrs if p[0] in ("~", "~i")],
                    "similar": [f"a{p[1]}" for p in ptrs if p[0] == "&"],
                    "gloss": gloss,
                }
        self.sense_key: dict[str, str] = {}
        self.senses: dict[tuple[str, str], list[tuple[int, str]]] = defaultdict(list)
        for line in (root / "index.sense").read_text(encoding="latin-1").splitlines():
            key, offset, sense_no, _count = line.split()
            lemma, rest = key.split("%", 1)
            pos = {"1": "n", "2": "v", "3": "a", "4": "r", "5": "a"}[rest[0]]
            sid = f"{pos}{offset}"
            self.sense_key[key.rsplit(":", 2)[0]] = sid
            self.senses[(lemma, pos)].append((int(sense_no), sid))

    def synset_of(self, key: str) -> str | None:
        return self.sense_key.get(key)


def build(verbnet: Path, wordnet: Path) -> dict:
    classes = verbnet_classes(verbnet)
    wn = WordNet(wordnet)
    verbs: dict[str, list[dict]] = defaultdict(list)
    for concept, cids in CONCEPTS.items():
        for top in cids:
            for cid in expand(classes, top):
                for member in classes[cid]["members"]:
                    if member in EXCLUDE.get(concept, ()) or member not in ONLY.get(concept, {member}):
                        continue
                    entry = {
                        "concept": concept,
                        "source": f"VerbNet {cid}",
                        "object_role": classes[cid]["object_role"],
                    }
                    if not any(e["concept"] == concept for e in verbs[member]):
                        verbs[member].append(entry)
    for concept, keys in WORDNET_SEEDS.items():
        for key in keys:
            sid = wn.synset_of(key)
            if sid is None:
                raise SystemExit(f"WordNet has no sense {key}")
            for lemma in wn.synsets[sid]["lemmas"]:
                if lemma in EXCLUDE.get(concept, ()) or any(e["concept"] == concept for e in verbs[lemma]):
                    continue
                verbs[lemma].append({"concept": concept, "source": f"WordNet {key}", "object_role": None})
    for lemma, (concept, role) in MANUAL.items():
        verbs[lemma].insert(
            0, {"concept": concept, "source": "manual (route instructions)", "object_role": role}
        )
    nouns: dict[str, list[str]] = {}
    keep: set[str] = set()
    for (lemma, pos), senses in wn.senses.items():
        if pos != "n" or not re.fullmatch(r"[a-z]+", lemma):
            continue
        sids = [sid for _, sid in sorted(senses)[:8] if wn.synsets[sid]["lexfile"] in NOUN_LEXFILES]
        if sids:
            nouns[lemma] = sids
            keep.update(sids)
    hypernyms: dict[str, list[str]] = {}
    for sid in sorted(keep):
        up, frontier = [], [sid]
        for _level in range(3):
            frontier = [h for s in frontier for h in wn.synsets[s]["hyper"]]
            up += frontier
        if up:
            hypernyms[sid] = sorted(set(up))
    adjectives: dict[str, list[str]] = {}
    for colour in COLOURS:
        syns = {colour}
        for _, sid in sorted(wn.senses.get((colour, "a"), []))[:1]:
            syns.update(lemma for lemma in wn.synsets[sid]["lemmas"] if re.fullmatch(r"[a-z]+", lemma))
        adjectives[colour] = sorted(syns - {colour})
    # "pink is a shade of red": colour nouns whose WordNet hypernym is another colour, or whose gloss says
    # "a (light|dark|...) shade/tint of <colour>" (WordNet 3.0: pink = "a light shade of red")
    shades: dict[str, list[str]] = {}
    for colour in COLOURS:
        for _, sid in sorted(wn.senses.get((colour, "n"), []))[:2]:
            gloss = wn.synsets[sid]["gloss"]
            said = re.findall(r"(?:shade|tint|hue) of (\w+)", gloss.split(";")[0])
            for h in wn.synsets[sid]["hyper"]:
                parents = [w for w in [*wn.synsets[h]["lemmas"], *said] if w in COLOURS and w != colour]
                if parents:
                    shades.setdefault(colour, [])
                    shades[colour] = sorted(set(shades[colour]) | set(parents))
    return {
        "provenance": {
            "verbnet": "VerbNet 3.4 (cu-clear/verbnet@ae8e9cfdc2c0d3414b748763612f1a0a34194cc1), VerbNet 3.0 "
            "licence; Kipper, Korhonen, Ryant, Palmer (2008)",
            "wordnet": "WordNet 3.0 (Princeton University, WordNet 3.0 licence), Debian wordnet-base",
            "script": "plugins/rbp-nlp/scripts/build_lexicon.py",
        },
        "verbs": dict(sorted(verbs.items())),
        "nouns": nouns,
        "hypernyms": hypernyms,
        "adjectives": adjectives,
        "shades": shades,
    }


def main() -> None:
    here = Path(__file__).resolve().parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--verbnet", type=Path, default=here.parents[2] / "../shared/data/nlp/verbnet3.4")
    ap.add_argument("--wordnet", type=Path, default=Path("/usr/share/wordnet"))
    ap.add_argument("--out", type=Path, default=here.parent / "rbp_nlp" / "data" / "lexicon.json")
    args = ap.parse_args()
    data = build(args.verbnet, args.wordnet)
    args.out.write_text(json.dumps(data, separators=(",", ":"), sort_keys=False) + "\n")
    print(
        f"{args.out}: {len(data['verbs'])} verbs, {len(data['nouns'])} nouns, "
        f"{len(data['hypernyms'])} synsets with hypernyms, {args.out.stat().st_size / 1e6:.2f} MB"
    )


if __name__ == "__main__":
    main()
