"""``run_node``'s stop rules: what fails once SIGINT has come is part of the stop; before it, it is an error."""

import pytest
import rclpy

from sepso_planner.nodes import spin


class FailingSpin:
    """Stands in for ``rclpy.spin``: raises what rclpy raises when SIGINT lands inside a message conversion."""

    def __init__(self, interrupt_first: bool):
        self.interrupt_first = interrupt_first

    def __call__(self, node):
        if self.interrupt_first:
            with pytest.raises(KeyboardInterrupt):
                spin._interrupted(2, None)
        raise RuntimeError("Unable to convert call argument '0' to Python object")


@pytest.fixture
def fresh_flag(monkeypatch):
    monkeypatch.setattr(spin, "_SIGINT", type(spin._SIGINT)())


def test_an_error_after_sigint_is_a_clean_stop(monkeypatch, fresh_flag):
    monkeypatch.setattr(rclpy, "spin", FailingSpin(interrupt_first=True))
    assert spin._spin(lambda: rclpy.create_node("spin_probe"), []) == 0
    assert spin._SIGINT.is_set()


def test_the_same_error_without_sigint_is_raised(monkeypatch, fresh_flag):
    monkeypatch.setattr(rclpy, "spin", FailingSpin(interrupt_first=False))
    with pytest.raises(RuntimeError, match="Unable to convert"):
        spin._spin(lambda: rclpy.create_node("spin_probe"), [])
