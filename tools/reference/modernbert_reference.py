"""Dev-time reference for the ModernBERT text encoder (crates/lafm/tests/text.rs): a SMALL random
`transformers.ModernBertModel` (no real weights offline), seeded, eager attention, saved as a Hugging
Face folder with the all-MiniLM-L6-v2 tokenizer.json (from `tools/test-assets.sh`'s package), plus
mean-pooled embeddings of a few strings (one longer than the sliding window) and one input's last
hidden state.

    .venv-ref/bin/python tools/reference/modernbert_reference.py "$(tools/test-assets.sh)"
"""
import json
import sys
from pathlib import Path

import torch
from tokenizers import Tokenizer
from transformers import ModernBertConfig, ModernBertModel

ROOT = Path(__file__).resolve().parents[2]
DIR = ROOT / "crates/lafm/tests/fixtures/tiny_modernbert"
OUT = ROOT / "crates/lafm/tests/fixtures/modernbert_reference.json"
TEXTS = [
    "pick up the black bowl between the plate and the ramekin and place it on the plate",
    "the",
    "Open the top drawer of the cabinet.",
    "turn on the stove",
    "LIFT the red block; then stack it on the green one!",
]

# The MiniLM WordPiece tokenizer cut down to the tokens the texts use (+ specials, single
# characters): the fixture folder stays small. No padding / truncation in the file.
full = json.loads((Path(sys.argv[1]) / "tokenizer.json").read_text())
big = Tokenizer.from_str(json.dumps(full))
big.no_padding()
big.no_truncation()
keep = {"[PAD]", "[UNK]", "[CLS]", "[SEP]", "[MASK]"}
keep |= {t for text in TEXTS for t in big.encode(text).tokens}
keep |= {c for c in "abcdefghijklmnopqrstuvwxyz0123456789.,;!?'"} | {"##" + c for c in "abcdefghijklmnopqrstuvwxyz"}
old = full["model"]["vocab"]
vocab = {t: i for i, t in enumerate(sorted(keep & old.keys(), key=old.get))}
full["model"]["vocab"] = vocab
full["added_tokens"] = [dict(a, id=vocab[a["content"]]) for a in full["added_tokens"] if a["content"] in vocab]
for v in full["post_processor"]["special_tokens"].values():
    v["ids"] = [vocab[t] for t in v["tokens"]]
full["padding"] = None
full["truncation"] = None
tok = Tokenizer.from_str(json.dumps(full))
torch.manual_seed(0)
cfg = ModernBertConfig(
    vocab_size=len(vocab), hidden_size=64, intermediate_size=96, num_hidden_layers=4, num_attention_heads=4,
    global_attn_every_n_layers=2, local_attention=8, global_rope_theta=160000.0, local_rope_theta=10000.0,
    max_position_embeddings=512, pad_token_id=vocab["[PAD]"], cls_token_id=vocab["[CLS]"], sep_token_id=vocab["[SEP]"],
    bos_token_id=vocab["[CLS]"], eos_token_id=vocab["[SEP]"], norm_bias=False, attention_bias=False, mlp_bias=False,
    initializer_range=0.2, attn_implementation="eager",
)
model = ModernBertModel(cfg).eval()
# Non-trivial norm weights (the init is all ones): the loader must apply them.
with torch.no_grad():
    for name, p in model.named_parameters():
        if "norm" in name:
            p.copy_(1.0 + 0.1 * torch.randn_like(p))
DIR.mkdir(parents=True, exist_ok=True)
model.save_pretrained(DIR, safe_serialization=True)
(DIR / "tokenizer.json").write_text(json.dumps(full))

enc = [tok.encode(t) for t in TEXTS]
lens = [len(e.ids) for e in enc]
assert max(lens) > cfg.local_attention, lens
L = max(lens)
ids = torch.tensor([e.ids + [cfg.pad_token_id] * (L - len(e.ids)) for e in enc])
mask = torch.tensor([[1] * n + [0] * (L - n) for n in lens])
with torch.no_grad():
    h = model(input_ids=ids, attention_mask=mask).last_hidden_state
    m = mask.unsqueeze(-1).float()
    emb = (h * m).sum(1) / m.sum(1)
    h0 = model(input_ids=ids[:1, : lens[0]]).last_hidden_state[0]
OUT.write_text(json.dumps({
    "model": "random ModernBertModel (tools/reference/modernbert_reference.py)", "texts": TEXTS, "lengths": lens,
    "embeddings": [[round(float(x), 7) for x in e] for e in emb],
    "hidden_ids": enc[0].ids,
    "hidden": [[round(float(x), 7) for x in r] for r in h0],
}) + "\n")
print(f"wrote {DIR} and {OUT}: lengths {lens}")
