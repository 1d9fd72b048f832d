"""The npm tools some tests run (glTF validator, TypeScript compiler), installed once into tests/node."""

import functools
import shutil
import subprocess
from pathlib import Path

NODE_DIR = Path(__file__).resolve().parent / "node"


@functools.lru_cache(maxsize=None)
def node_dir() -> Path:
    """tests/node with its node_modules installed from the lockfile (npm ci) if they are missing."""
    for tool in ("node", "npm"):
        assert shutil.which(tool), f"{tool} is not installed; .ci/run installs it (apt-get install nodejs npm)"
    if not (NODE_DIR / "node_modules" / "gltf-validator").is_dir() or not (NODE_DIR / "node_modules" / "typescript").is_dir():
        subprocess.run(["npm", "ci", "--no-audit", "--no-fund", "--silent"], cwd=NODE_DIR, check=True, timeout=600)
    return NODE_DIR
