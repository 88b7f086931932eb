import numpy as np

from eace_opt.mapping.summed_area import box_counts, summed_area_table


def test_box_counts_match_direct_sums() -> None:
    rng = np.random.default_rng(0)
    mask = rng.random((7, 5, 6)) < 0.3
    sat = summed_area_table(mask)
    lo = rng.integers(0, 4, size=(50, 3))
    hi = lo + rng.integers(0, 3, size=(50, 3))
    hi = np.minimum(hi, mask.shape)
    got = box_counts(sat, lo, hi)
    want = [mask[a[0] : b[0], a[1] : b[1], a[2] : b[2]].sum() for a, b in zip(lo, hi, strict=True)]
    assert got.tolist() == want
