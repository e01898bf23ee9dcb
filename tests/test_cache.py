"""Modal-basis cache: the same definition hits, any changed field misses."""
import dataclasses

import numpy as np
import pytest

from bridges import Bearing, BridgeDefinition, Damping, ModeSelection, Section, Track
from bridges.beam_model import build_beam_basis
from bridges.cache import cache_dir, cached, definition_key

BASE = BridgeDefinition(spans=(20.0,), modes=ModeSelection(count=4), section=Section(width=4.0, height=1.6))


def counting_builder():
    calls = []

    def build(defn):
        calls.append(defn)
        return build_beam_basis(defn)
    return build, calls


def test_same_definition_hits_and_returns_the_same_basis():
    build, calls = counting_builder()
    a, hit_a = cached(BASE, build)
    b, hit_b = cached(BridgeDefinition(spans=(20.0,), modes=ModeSelection(count=4),
                                       section=Section(width=4.0, height=1.6)), build)
    assert (hit_a, hit_b) == (False, True)
    assert len(calls) == 1
    assert np.array_equal(a.shapes, b.shapes) and np.array_equal(a.frequencies, b.frequencies)
    assert a.key == b.key and len(list(cache_dir().glob("*.npz"))) == 1
    for name in a.responses:
        assert np.array_equal(a.responses[name].static, b.responses[name].static)


@pytest.mark.parametrize("change", [
    dict(spans=(20.5,)),
    dict(section=Section(width=4.0, height=1.6, web_thickness=0.41)),
    dict(damping=Damping(kind="modal", ratio=0.02)),
    dict(tracks=(Track(rail_height=0.6),)),
    dict(modes=ModeSelection(count=5)),
    dict(superimposed_mass=1.0),
    dict(bearings=(Bearing("pinned"), Bearing("elastic", kx=0.0, kz=1e9))),
])
def test_any_changed_field_misses(change):
    build, calls = counting_builder()
    cached(BASE, build)
    other = dataclasses.replace(BASE, **change)
    assert definition_key(other) != definition_key(BASE)
    _, hit = cached(other, build)
    assert not hit and len(calls) == 2


def test_corrupt_cache_file_is_rebuilt():
    build, calls = counting_builder()
    cached(BASE, build)
    path = cache_dir() / f"{definition_key(BASE)}.npz"
    path.write_bytes(b"not an npz")
    _, hit = cached(BASE, build)
    assert not hit and len(calls) == 2


def _damage_and_reload(damage):
    """Build and cache BASE, damage its entry with ``damage(bytes) -> bytes``, load again: the
    entry must be a miss (rebuilt, not an exception), and the next load a hit again."""
    build, calls = counting_builder()
    a, _ = cached(BASE, build)
    path = cache_dir() / f"{definition_key(BASE)}.npz"
    path.write_bytes(damage(path.read_bytes()))
    b, hit = cached(BASE, build)
    assert not hit and len(calls) == 2
    assert np.array_equal(a.shapes, b.shapes)
    _, hit = cached(BASE, build)                    # the rebuilt entry was written back intact
    assert hit and len(calls) == 2
    assert not list(cache_dir().glob("*.tmp"))      # no temporary file left beside it


@pytest.mark.parametrize("keep", [0.0, 0.01, 0.5, 0.99])
def test_truncated_or_empty_cache_entry_is_rebuilt(keep):
    """A cache write cut short (full disk, killed process): empty or truncated files; before the fix
    these raised BadZipFile/EOFError on every later run."""
    _damage_and_reload(lambda data: data[:int(keep * len(data))])


@pytest.mark.slow
def test_bit_flipped_cache_entries_are_rebuilt():
    """Single-bit flips all over the file (20 places spread over it): each is a miss or — for the
    few header bytes no checksum covers (timestamps, local-header copies) — a hit with the intact
    basis; never an exception, never a different basis."""
    build, calls = counting_builder()
    good, _ = cached(BASE, build)
    path = cache_dir() / f"{definition_key(BASE)}.npz"
    data = path.read_bytes()
    for pos in range(13, len(data), len(data) // 20):
        flipped = bytearray(data)
        flipped[pos] ^= 1 << (pos % 8)
        path.write_bytes(bytes(flipped))
        basis, hit = cached(BASE, build)
        assert np.array_equal(basis.shapes, good.shapes) and np.array_equal(basis.frequencies, good.frequencies)
        if not hit:
            assert path.read_bytes() != bytes(flipped)      # rebuilt and written back
