"""robustness's silence: from each sim frame to the node's next output in the order the node published them, less
that output's plan time; and the delivery to the watcher, apart."""

import robustness


def status(plan_ms=None, code=0):
    doc = {"code": code, "status": "OK" if code == 0 else "SKIPPED"}
    return doc if plan_ms is None else {**doc, "plan_time_ms": plan_ms}


def test_the_silence_is_counted_in_publishing_order_not_callback_order():
    """A plan seen late by the watcher's executor still ended the silence when it was published."""
    frames = [(10, 0)]
    events = [  # (published s, kind, stamp, doc), as the callbacks appended them: the status first
        (9.990, "plan", (9, 966_000_000), None),
        (10.060, "status", (10, 0), status(plan_ms=15.0)),
        (10.020, "plan", (10, 0), None),
    ]
    assert abs(robustness.longest_silence_s(frames, events, 9.0, 11.0) - 0.005) < 1e-9


def test_a_frame_answered_skipped_is_not_silent_and_one_never_answered_is():
    """A SKIPPED status is an output; a frame with no output before the phase ends is silent until then."""
    events = [(10.004, "status", (10, 0), status(code=28)), (10.050, "plan", (10, 33_000_000), None),
              (10.051, "status", (10, 33_000_000), status(plan_ms=15.0))]
    assert abs(robustness.longest_silence_s([(10, 0)], events, 9.0, 11.0) - 0.004) < 1e-9
    assert abs(robustness.longest_silence_s([(10, 900_000_000)], events, 9.0, 11.0) - 0.1) < 1e-6


def test_frames_answered_count_every_final_answer_of_a_sim_frame_once():
    """A plan's status, a refusal and SKIPPED close a frame; a life-cycle notice does not."""
    frames = [(10, 0), (10, 500_000_000), (11, 0)]
    events = [(10.02, "plan", (10, 0), None), (10.021, "status", (10, 0), status(plan_ms=12.0)),
              (10.51, "status", (10, 500_000_000), status(code=28)),
              (11.01, "status", None, {"code": 22, "status": "ENGINE_BUILT"})]
    assert robustness.answered_per_s(frames, events, 10.0, 12.0) == 1.0


def test_an_output_published_on_time_but_delivered_late_is_the_middlewares_delay_not_the_nodes_silence():
    """The planner answered within 20 ms; the watcher got it 340 ms later: silence 5 ms, delivery 340 ms."""
    frames = [(10, 0)]
    events = [(10.020, "plan", (10, 0), None), (10.021, "status", (10, 0), status(plan_ms=15.0))]
    deliveries = [(10.020, 0.340), (10.021, 0.339), (11.5, 0.9)]  # the last one outside the phase
    figures = robustness.phase_figures(events, frames, 9.0, 11.0, deliveries)
    assert abs(figures["longest_silence_ms"] - 5.0) < 1e-6 and abs(figures["longest_delivery_ms"] - 340.0) < 1e-6


def test_the_default_run_leaves_out_the_join_phase_which_can_be_asked_for():
    """``join`` only measures what a process joining the graph does to the others: asked for, not default."""
    assert "join" not in robustness.parse_args([]).phases
    assert robustness.parse_args(["--phases", "quiet,join,join"]).phases == ["quiet", "join", "join"]


class Reply:
    """A settled or pending SetParameters future, as far as ``settle`` looks at one."""

    def __init__(self, successful=None):
        self.successful = successful

    def done(self):
        return self.successful is not None

    def result(self):
        return type("Response", (), {"results": [type("Result", (), {"successful": self.successful})()]})()


def test_the_storm_counts_refusals_and_gives_up_a_request_whose_reply_never_came():
    """So lost replies cannot hold all 8 request slots and stop the storm for the rest of a phase."""
    refused, accepted, lost, fresh = Reply(False), Reply(True), Reply(), Reply()
    n_refused, given_up, waiting = robustness.settle(
        [(refused, 9.0), (accepted, 9.5), (lost, 8.9), (fresh, 9.8)], now=10.0, timeout=1.0)
    assert n_refused == 1 and given_up == [lost] and waiting == [(fresh, 9.8)]
