#!/usr/bin/env bash
# Create .venv in this checkout and install the project into it.
#   bash scripts/setup.sh          runtime only
#   bash scripts/setup.sh test     with the test, docs and maze extras (the tests build the docs
#                                  site and run the PointMaze recipes)
#
# torch: SB3 needs torch, and a plain `pip install torch` on Linux takes a CUDA build of several GB.
# On a machine without an NVIDIA driver we install a CPU build first, then the project, whose
# `torch>=2.3` requirement is then already met. Where to take it from, in order:
#   1. $TORCH_SPEC if set (e.g. TORCH_SPEC="torch==2.5.1"), passed to pip as is;
#   2. a torch wheel in pip's local find-links (offline; on our CI machines, the CPU wheel on disk);
#   3. the PyTorch CPU index (https://download.pytorch.org/whl/cpu), any version.
# With a GPU (nvidia-smi found), pip picks torch from PyPI as usual. Nothing pins users to one torch.
set -euo pipefail
cd "$(dirname "$0")/.."
extra="${1:-}"
if [ "$extra" = test ]; then extra="test,docs,maze"; fi
py="${PYTHON:-python3}"
[ -x .venv/bin/python ] || "$py" -m venv .venv
pip=(.venv/bin/python -m pip)
"${pip[@]}" install -q --upgrade pip >/dev/null 2>&1 || true
if ! .venv/bin/python -c "import torch" >/dev/null 2>&1; then
  if [ -n "${TORCH_SPEC:-}" ]; then
    "${pip[@]}" install -q "$TORCH_SPEC"
  elif command -v nvidia-smi >/dev/null 2>&1; then
    echo "setup: NVIDIA driver found, torch comes from PyPI with the project"
  elif "${pip[@]}" install -q --no-index --no-deps torch >/dev/null 2>&1 \
       && [[ "$(.venv/bin/python -c 'import importlib.metadata as m; print(m.version("torch"))')" == *+cpu ]]; then
    local_torch="$(.venv/bin/python -c 'import importlib.metadata as m; print(m.version("torch"))')"
    echo "setup: CPU torch $local_torch from a local wheel"
    "${pip[@]}" install -q "torch==$local_torch"   # its dependencies, from the index
  else
    .venv/bin/python -m pip uninstall -q -y torch >/dev/null 2>&1 || true
    echo "setup: CPU torch from https://download.pytorch.org/whl/cpu"
    "${pip[@]}" install -q torch --index-url https://download.pytorch.org/whl/cpu
  fi
fi
if [ -n "$extra" ]; then
  "${pip[@]}" install -q -e ".[$extra]"
else
  "${pip[@]}" install -q -e .
fi
echo "setup: done ($(.venv/bin/python -c 'import torch; print("torch", torch.__version__)'))"
