"""Regenerate granet's bundled datasets (run from the repository root: python datasets/make.py).

Each dataset is made by the command recorded in granet/datasets/_recipes.py and in
manifest.json; the same command and seed give the same files.
"""

from pathlib import Path

import granet.datasets

if __name__ == "__main__":
    man = granet.datasets.make(Path(__file__).parent)
    for name, entry in sorted(man["datasets"].items()):
        print(f"{name:15s} {entry['n_grains']:5d} grains {entry['n_contacts']:5d} contacts  {entry['command']}")
