"""join_stall's figures: the longest gap between receptions, when it began, and the longest delivery."""

import join_stall


def test_a_stream_held_back_shows_its_gap_when_it_began_and_its_late_delivery():
    launched = 100.0
    received = [(100.50, 100.499), (100.533, 100.532), (100.866, 100.566), (100.870, 100.599)]  # (received, published)
    f = join_stall.stream_figures(received, launched)
    assert abs(f["gap_ms"] - 333.0) < 1e-6 and abs(f["gap_at_s"] - 0.533) < 1e-9 and abs(f["delivery_ms"] - 300.0) < 1e-6


def test_an_empty_stream_has_no_gap():
    assert join_stall.stream_figures([], 0.0) == {"gap_ms": 0.0, "gap_at_s": 0.0, "delivery_ms": 0.0}
