"""The shared infrastructure of _io: the atomic writer and the numba cache guard."""

import pytest

from anguilliform._io import atomic_path, write_text_atomic
from anguilliform.numerics.kernel_cache import drop_stale_kernel_cache


def test_atomic_path_replaces_on_success_and_leaves_nothing_on_error(tmp_path):
    target = tmp_path / "sub" / "out.txt"
    write_text_atomic(target, "first")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half written")
        raise RuntimeError("crash while writing")
    assert target.read_text() == "first"  # the old file is untouched
    assert sorted(p.name for p in target.parent.iterdir()) == ["out.txt"]  # no stray .tmp


def test_kernel_cache_is_dropped_when_a_source_changes(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    model, numerics = tmp_path / "model", tmp_path / "numerics"
    for pkg in (model, numerics):
        (pkg / "__pycache__").mkdir(parents=True)
        (pkg / "term.py").write_text("from numba import njit\nx = 1\n")
        (pkg / "__pycache__" / "term.cpython-311.pyc").write_text("bytecode")  # not numba's
        (pkg / ".#term.py").symlink_to(pkg / "gone.py")  # an editor's lock file: a dead link

    def cache():
        for pkg in (model, numerics):
            (pkg / "__pycache__" / "rhs.rhs_kernel-1.py311.nbi").write_text("index")
            (pkg / "__pycache__" / "rhs.rhs_kernel-1.py311.1.nbc").write_text("code")

    def cached():
        return sorted(p.name for pkg in (model, numerics) for p in pkg.glob("__pycache__/*.nb?"))

    cache()
    assert drop_stale_kernel_cache(model, numerics)  # no stamp yet: unknown sources
    assert cached() == []
    cache()
    assert not drop_stale_kernel_cache(model, numerics)  # unchanged sources: the cache stays
    assert len(cached()) == 4
    (model / "swimmer.py").write_text("x = 3\n")  # no compiled code: the cache stays
    assert not drop_stale_kernel_cache(model, numerics)
    (numerics / "term.py").write_text("from numba import njit\nx = 2\n")  # an edited kernel
    assert drop_stale_kernel_cache(model, numerics)
    assert cached() == []
    assert all((pkg / "__pycache__" / "term.cpython-311.pyc").exists() for pkg in (model, numerics))
    cache()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))  # not ours to manage
    (numerics / "term.py").write_text("from numba import njit\nx = 4\n")
    assert not drop_stale_kernel_cache(model, numerics)
    assert len(cached()) == 4
