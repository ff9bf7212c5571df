"""A tiny random-weight llama model in GGUF, written by the tests for a real llama.cpp server.

Two blocks of width 64 over a byte-fallback SentencePiece vocabulary (control tokens, the 256 bytes, the
printable ASCII characters): about half a megabyte, loaded in well under a second. It says nothing sensible,
which is the point: under a grammar every answer must still parse, seeds must repeat and differ, and the
translator's voting must cope with whatever comes. Residual dimension 0 is held at a constant, so that the
end-of-text logit is a fixed margin above the others and answers stop soon after the grammar allows it.

    python tiny_model.py OUT.gguf
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

WIDTH, BLOCKS, HEADS, FFN, CONTEXT = 64, 2, 4, 128, 2048
CHAT_TEMPLATE = (
    "{% for m in messages %}<|{{ m['role'] }}|>{{ m['content'] }}\n{% endfor %}"
    "{% if add_generation_prompt %}<|assistant|>{% endif %}"
)
NORMAL, UNKNOWN, CONTROL, BYTE = 1, 2, 3, 6


def _vocabulary() -> tuple[list[str], list[float], list[int]]:
    tokens = ["<unk>", "<s>", "</s>"]
    types = [UNKNOWN, CONTROL, CONTROL]
    tokens += [f"<0x{b:02X}>" for b in range(256)]
    types += [BYTE] * 256
    for c in range(33, 127):
        tokens.append(chr(c))
        types.append(NORMAL)
    tokens.append("\u2581")  # SentencePiece's space
    types.append(NORMAL)
    scores = [0.0] * 3 + [-1000.0] * 256 + [-1.0] * (len(tokens) - 259)
    return tokens, scores, types


def write(path: str | Path, seed: int = 0, eos_weight: float = 0.3) -> Path:
    """Write the model to ``path`` (deterministic for a given ``seed``)."""
    import gguf

    rng = np.random.default_rng(seed)
    tokens, scores, types = _vocabulary()
    writer = gguf.GGUFWriter(str(path), "llama")
    writer.add_name("rbp-tiny-random")
    writer.add_context_length(CONTEXT)
    writer.add_embedding_length(WIDTH)
    writer.add_block_count(BLOCKS)
    writer.add_feed_forward_length(FFN)
    writer.add_head_count(HEADS)
    writer.add_head_count_kv(HEADS)
    writer.add_rope_dimension_count(WIDTH // HEADS)
    writer.add_layer_norm_rms_eps(1e-5)
    writer.add_file_type(gguf.LlamaFileType.ALL_F32)
    writer.add_tokenizer_model("llama")
    writer.add_token_list(tokens)
    writer.add_token_scores(scores)
    writer.add_token_types(types)
    writer.add_bos_token_id(1)
    writer.add_eos_token_id(2)
    writer.add_unk_token_id(0)
    writer.add_add_bos_token(True)
    writer.add_chat_template(CHAT_TEMPLATE)

    def weight(*shape: int, scale: float = 0.05) -> np.ndarray:
        return (rng.standard_normal(shape) * scale).astype(np.float32)

    embedding = weight(len(tokens), WIDTH, scale=0.5)
    embedding[:, 0] = 8.0  # dimension 0: a constant the blocks below never write to
    writer.add_tensor("token_embd.weight", embedding)
    for i in range(BLOCKS):
        out, down = weight(WIDTH, WIDTH), weight(WIDTH, FFN)
        out[0, :] = 0.0
        down[0, :] = 0.0
        tensors = {
            "attn_norm.weight": np.ones(WIDTH, np.float32),
            "attn_q.weight": weight(WIDTH, WIDTH),
            "attn_k.weight": weight(WIDTH, WIDTH),
            "attn_v.weight": weight(WIDTH, WIDTH),
            "attn_output.weight": out,
            "ffn_norm.weight": np.ones(WIDTH, np.float32),
            "ffn_gate.weight": weight(FFN, WIDTH),
            "ffn_up.weight": weight(FFN, WIDTH),
            "ffn_down.weight": down,
        }
        for name, value in tensors.items():
            writer.add_tensor(f"blk.{i}.{name}", value)
    writer.add_tensor("output_norm.weight", np.ones(WIDTH, np.float32))
    output = weight(len(tokens), WIDTH, scale=0.3)
    output[:, 0] = 0.0
    output[2, 0] = eos_weight  # end of text: a fixed margin (about 8 × eos_weight) through dimension 0
    writer.add_tensor("output.weight", output)
    writer.write_header_to_file()
    writer.write_kv_data_to_file()
    writer.write_tensors_to_file()
    writer.close()
    return Path(path)


if __name__ == "__main__":
    print(write(sys.argv[1]))
