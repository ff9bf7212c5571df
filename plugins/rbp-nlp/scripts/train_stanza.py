"""Rebuild the stanza English models offline from Universal Dependencies treebanks (CPU-sized settings).

This is the recipe of ``../shared/models/stanza-en`` (see its README for scores), kept in the project so that
a user with no internet can rebuild or improve the models. Hours of CPU: never run it in tests or CI.

    python plugins/rbp-nlp/scripts/train_stanza.py --ud-dir ../shared/data/nlp --out models/stanza-en
    python plugins/rbp-nlp/scripts/train_stanza.py ... --extra-train UD_English-Atis   # more imperatives
    export RBP_STANZA_DIR=models/stanza-en

Each step runs stanza's own trainer (``python -m stanza.models.<trainer>``; the ``stanza.utils.training``
wrappers call ``stanza.download`` and cannot run offline), with ``--no_pretrain`` and no character language
model, neither of which can be obtained offline. ``--only`` runs some steps; ``--dry-run`` prints them.
The models are derived from the treebanks (UD English-EWT: CC BY-SA 4.0) - keep their attribution.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from pathlib import Path

STEPS = ("tokenize", "mwt", "lemma", "pos", "depparse")
TAGGER = (
    "--no_pretrain --share_hid --char_hidden_dim 128 --char_emb_dim 64 --hidden_dim 128 "
    "--deep_biaff_hidden_dim 128 --batch_size 64 --max_steps 4000 --eval_interval 200"
)
PARSER = (
    "--no_pretrain --hidden_dim 200 --num_layers 2 --char_hidden_dim 128 --char_emb_dim 64 "
    "--deep_biaff_hidden_dim 200 --deep_biaff_output_dim 100 --batch_size 1500 --max_steps 4000 "
    "--eval_interval 200 --second_optim_start_step 2000"
)
LEMMA_SEQ2SEQ = "--hidden_dim 100 --emb_dim 50 --num_epoch 3 --batch_size 100"


def treebank_files(ud_dir: Path, name: str) -> tuple[Path, Path]:
    folder = ud_dir / name
    train = sorted(folder.glob("*-ud-train.conllu"))
    dev = sorted(folder.glob("*-ud-dev.conllu"))
    if not train or not dev:
        raise SystemExit(f"{folder} needs a *-ud-train.conllu and a *-ud-dev.conllu")
    return train[0], dev[0]


def concatenate(parts: list[Path], out: Path) -> Path:
    out.write_text("".join(p.read_text().rstrip("\n") + "\n\n" for p in parts))
    return out


def commands(ud_dir: Path, out: Path, work: Path, extra: list[str]) -> dict[str, list[list[str]]]:
    train, dev = treebank_files(ud_dir, "UD_English-EWT")
    if extra:
        train = concatenate([train, *(treebank_files(ud_dir, e)[0] for e in extra)], work / "train.conllu")
    py = [sys.executable, "-m"]
    common = ["--shorthand", "en_ewt", "--cpu"]
    txt, dev_txt = work / "train.txt", work / "dev.txt"
    labels, dev_labels = work / "train.toklabels", work / "dev.toklabels"
    mwt_json = work / "train.mwt.json"

    def m(module: str, flags: str, *args: str | Path) -> list[str]:
        return [*py, module, *shlex.split(flags), *map(str, args)]

    return {
        "tokenize": [
            m("stanza.utils.datasets.conllu_to_text", "", train, txt),
            m("stanza.utils.datasets.conllu_to_text", "", dev, dev_txt),
            m("stanza.utils.datasets.prepare_tokenizer_data", "", txt, train, "-o", labels, "-m", mwt_json),
            m(
                "stanza.utils.datasets.prepare_tokenizer_data",
                "",
                dev_txt,
                dev,
                "-o",
                dev_labels,
                "-m",
                work / "dev.mwt.json",
            ),
            m(
                "stanza.models.tokenizer",
                "--max_seqlen 300 --steps 2000 --lang en",
                "--mode",
                "train",
                "--txt_file",
                txt,
                "--label_file",
                labels,
                "--mwt_json_file",
                mwt_json,
                "--dev_txt_file",
                dev_txt,
                "--dev_label_file",
                dev_labels,
                "--dev_conll_gold",
                dev,
                "--conll_file",
                work / "dev.tok.conllu",
                "--save_dir",
                out,
                "--save_name",
                "en_ewt_small_tokenizer.pt",
                *common,
            ),
        ],
        "mwt": [
            m(
                "stanza.models.mwt_expander",
                "--dict_only --lang en",
                "--train_file",
                train,
                "--eval_file",
                dev,
                "--output_file",
                work / "dev.mwt.conllu",
                "--gold_file",
                dev,
                "--save_dir",
                out,
                "--save_name",
                "en_ewt_dict_mwt_expander.pt",
                *common,
            ),
        ],
        "lemma": [
            m(
                "stanza.models.lemmatizer",
                "--dict_only",
                "--train_file",
                train,
                "--eval_file",
                dev,
                "--output_file",
                work / "dev.lemma.conllu",
                "--save_dir",
                out,
                "--save_name",
                "en_ewt_dict_lemmatizer.pt",
                *common,
            ),
            m(
                "stanza.models.lemmatizer",
                LEMMA_SEQ2SEQ,
                "--train_file",
                train,
                "--eval_file",
                dev,
                "--output_file",
                work / "dev.lemma.conllu",
                "--save_dir",
                out,
                "--save_name",
                "en_ewt_small_lemmatizer.pt",
                *common,
            ),
        ],
        "pos": [
            m(
                "stanza.models.tagger",
                TAGGER,
                "--train_file",
                train,
                "--eval_file",
                dev,
                "--output_file",
                work / "dev.pos.conllu",
                "--save_dir",
                out,
                "--save_name",
                "en_ewt_small_tagger.pt",
                *common,
            ),
        ],
        "depparse": [
            m(
                "stanza.models.parser",
                PARSER,
                "--train_file",
                train,
                "--eval_file",
                dev,
                "--output_file",
                work / "dev.depparse.conllu",
                "--save_dir",
                out,
                "--save_name",
                "en_ewt_small_parser.pt",
                *common,
            ),
        ],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ud-dir", type=Path, required=True, help="folder holding UD_English-EWT (and extras)")
    ap.add_argument("--out", type=Path, required=True, help="where the .pt models go (RBP_STANZA_DIR)")
    ap.add_argument("--work", type=Path, help="scratch folder (default: OUT/work)")
    ap.add_argument(
        "--extra-train",
        action="append",
        default=[],
        metavar="TREEBANK",
        help="another UD treebank folder whose train set is added (e.g. UD_English-Atis)",
    )
    ap.add_argument("--only", action="append", choices=STEPS, help="run only these steps")
    ap.add_argument("--dry-run", action="store_true", help="print the commands, run nothing")
    args = ap.parse_args(argv)
    work = args.work or args.out / "work"
    if not args.dry_run:
        args.out.mkdir(parents=True, exist_ok=True)
        work.mkdir(parents=True, exist_ok=True)
    plan = commands(args.ud_dir, args.out, work, args.extra_train)
    for step in args.only or STEPS:
        for cmd in plan[step]:
            print("+", shlex.join(cmd), flush=True)
            if not args.dry_run:
                subprocess.run(cmd, check=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
