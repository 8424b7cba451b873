"""Dev-time reference for the BERT text encoder (crates/lafm/tests/text.rs): sentence-transformers'
embeddings of a few task strings with the real all-MiniLM-L6-v2 (mean pooling + Normalize), from
the folder that `tools/test-assets.sh` installs.

    .venv-ref/bin/python tools/reference/minilm_reference.py "$(tools/test-assets.sh)"
"""
import json
import sys
from pathlib import Path

from sentence_transformers import SentenceTransformer

OUT = Path(__file__).resolve().parents[2] / "crates/lafm/tests/fixtures/minilm_reference.json"
TEXTS = [
    "pick up the black bowl between the plate and the ramekin and place it on the plate",
    "Open the top drawer of the cabinet.",
    "put both the alphabet soup and the tomato sauce in the basket",
    "turn on the stove",
    "LIFT the red block; then stack it on the green one!",
]

model = SentenceTransformer(sys.argv[1], device="cpu")
emb = model.encode(TEXTS, convert_to_numpy=True)
OUT.write_text(json.dumps({"model": "sentence-transformers/all-MiniLM-L6-v2", "texts": TEXTS,
                           "embeddings": [[round(float(x), 7) for x in e] for e in emb]}) + "\n")
print(f"wrote {OUT} ({emb.shape})")
