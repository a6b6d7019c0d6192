"""What a test costs beyond agent code's own work (issue 17), cut without changing a
verdict: the answer's bounds, the states' encoding, the worker's notes of what runs, the
process table, the next request sent while the grader judges (design notes 85, 86 and 88)."""

from __future__ import annotations

import copy
import json
import os
import subprocess
import sys

import pytest
from hypothesis import given
from hypothesis import strategies as st

from autograder import kinds, protocol
from autograder.sandbox import child, grader, isolation

from .conftest import ROOT

# -- the answer's bounds: the quick look and the walk agree --------------------------
texts = st.one_of(
    st.text(alphabet='ab"\\ ', max_size=5),
    st.sampled_from(["\ud800", "a\udfffb", "\u00e9t\u00e9", "\u202e"]),  # a lone surrogate
    st.integers(0, 2).map(lambda extra: "x" * (grader.TEXT_CHARS - 1 + extra)),
    st.integers(0, 2).map(lambda extra: "k" * (199 + extra)),
)
leaves = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), texts)
values = st.recursive(
    leaves,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(texts, inner, max_size=3)),
    max_leaves=30,
)


def _walked(message: dict, output_chars: int):
    """The answer as the exact walk alone leaves it (or the error it raises)."""
    try:
        grader._bound_walk(message, output_chars)
    except ValueError as error:
        return ("refused", str(error))
    return grader._bound_error_texts(message)


def _bounded(message: dict, output_chars: int):
    try:
        return grader.answer_bounds(message, output_chars)
    except ValueError as error:
        return ("refused", str(error))


def _nested(depth: int):
    value: object = "x"
    for _ in range(depth):
        value = [value]
    return value


@given(
    values,
    st.one_of(st.just(""), texts, st.integers(0, 2).map(lambda n: "o" * (1099 + n))),
    st.sampled_from([100, 8000, 20_000]),
    st.integers(grader.ANSWER_DEPTH - 3, grader.ANSWER_DEPTH + 1),
)
def test_the_quick_look_at_an_answer_changes_and_refuses_what_the_walk_does(
    result, output, output_chars, depth
):
    for message in (
        {"ok": True, "result": result, "output": output},
        {"ok": False, "error": {"message": output, "traceback": result}, "output": result},
        {"ok": True, "result": [_nested(depth - 2), result]},
    ):
        expected = _walked(copy.deepcopy(message), output_chars)
        assert repr(_bounded(copy.deepcopy(message), output_chars)) == repr(expected)


def test_the_quick_look_leaves_the_walk_a_large_answer():
    wide = {"ok": True, "result": [[0.5] * 1000] * (grader.ANSWER_ITEMS // 1000 + 1)}
    assert not grader._within_bounds(wide, 100)
    with pytest.raises(ValueError, match="larger than"):
        grader.answer_bounds(wide, 100)


# -- states: the grid cell's short path is the general rule ----------------------------
states = st.recursive(
    st.one_of(st.integers(), st.booleans(), st.text(max_size=3), st.floats(allow_nan=False)),
    lambda inner: st.lists(inner, max_size=3),
    max_leaves=6,
)


def _decode(state):
    return tuple(_decode(part) for part in state) if isinstance(state, list) else state


def _encode(state):
    return [_encode(part) for part in state] if isinstance(state, tuple) else state


@given(states)
def test_states_decode_and_encode_as_the_general_rule_says(state):
    decoded = protocol.decode_state(state)
    assert repr(decoded) == repr(_decode(state))
    assert repr(protocol.encode_state(decoded)) == repr(_encode(decoded))


@given(st.one_of(st.floats(), st.integers(), st.booleans(), st.none(), st.text(max_size=3)))
def test_numbers_encode_as_before(value):
    import math
    import numbers

    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        number = float(value)
        expected = number if math.isfinite(number) else {"__nonfinite__": repr(number)}
    else:
        expected = {"__type__": type(value).__name__, "repr": repr(value)}
    assert repr(protocol.encode_number(value)) == repr(expected)


# -- the worker's note of the call that failed ------------------------------------------
def _failure(tmp_path, files: dict, test_file: str) -> str:
    """The message the worker gives for the exception ``work`` raises on ``test_file``
    with the agent files ``files`` (this process plays the worker)."""
    folder = tmp_path / "agent"
    folder.mkdir()
    for name, source in files.items():
        (folder / name).write_text(source, encoding="utf-8")
    with open(os.path.join(ROOT, "test_cases", test_file), encoding="utf-8") as handle:
        data = json.load(handle)
    kind = kinds.get(data["kind"])
    context = child.Context(str(folder))
    with pytest.raises(Exception) as raised:
        kinds.run_work(data["kind"], json.loads(json.dumps(kind.payload(data))), context)
    return child._describe_error(raised.value, context)["message"]


LEARNER = """
class QLearningAgent:
    def __init__(self, **args):
        self.updates = 0
    def update(self, state, action, nextState, reward):
        self.updates += 1
        if self.updates == 3:
            raise ValueError("the third")
    def getValue(self, state):
        return 0.0
    def getQValue(self, state, action):
        return 0.0
    def getPolicy(self, state):
        return None
"""


def test_a_failed_update_is_named_with_its_arguments_and_number(tmp_path):
    message = _failure(tmp_path, {"qlearningAgents.py": LEARNER}, "q6/02-tiny-column.json")
    path = os.path.join(ROOT, "test_cases", "q6", "02-tiny-column.json")
    with open(path, encoding="utf-8") as handle:
        state, action, next_state, reward = json.load(handle)["transitions"][2]
    state, next_state = tuple(state), tuple(next_state)
    assert message == (
        f"ValueError: the third (while calling update({state!r}, {action!r}, "
        f"{next_state!r}, {reward!r}) (update 3))"
    )


PLANNER = """
class ValueIterationAgent:
    def __init__(self, mdp, discount, iterations):
        self.mdp = mdp
    def getValue(self, state):
        return 0.0
    def getQValue(self, state, action):
        if state == (0, 1) and action == "south":
            raise KeyError(state)
        return 0.0
    def getPolicy(self, state):
        return None
"""


def test_a_failed_reading_is_named_with_its_method_and_arguments(tmp_path):
    message = _failure(tmp_path, {"valueIterationAgents.py": PLANNER}, "q1/01-tiny-column.json")
    assert message == "KeyError: (0, 1) (while calling getQValue((0, 1), 'south'))"


def test_a_method_the_agent_lacks_is_missing_where_the_reading_began(tmp_path):
    lacking = PLANNER.replace("def getValue", "def notGetValue")
    message = _failure(tmp_path, {"valueIterationAgents.py": lacking}, "q1/01-tiny-column.json")
    assert message.startswith("AttributeError: ")
    assert message.endswith("(while reading the agent after 0 iterations)")


# -- the process table -------------------------------------------------------------------
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")
def test_the_process_table_finds_what_a_process_started_below_it():
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        table = isolation._process_table()
        assert table is not None and table[sleeper.pid][1] == os.getpid()
        assert table[os.getpid()][2] == os.getpgid(0)
        assert sleeper.pid in isolation.strays(os.getpid(), group=False)
    finally:
        sleeper.kill()
        sleeper.wait()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")
def test_a_process_whose_first_thread_ended_while_others_run_is_still_found():
    """Its first thread gone (pthread_exit), /proc shows the process as a zombie while its
    other threads run on: still a stray to stop, and its user's process."""
    import time

    code = (
        "import ctypes, threading\n"
        "def spin():\n"
        "    while True: pass\n"
        "threading.Thread(target=spin).start()\n"
        "ctypes.CDLL(None).pthread_exit(None)\n"
    )
    leader = subprocess.Popen([sys.executable, "-c", code])
    try:
        deadline = time.monotonic() + 30
        while isolation.proc_stat(str(leader.pid))[:1] != b"Z":
            assert time.monotonic() < deadline
            time.sleep(0.02)
        assert leader.pid in isolation.strays(os.getpid(), group=False)
        assert leader.pid in isolation.process_users()
        assert isolation.stop_strays(os.getpid(), group=False) >= 1
        leader.wait(timeout=30)  # killed: its threads too
    finally:
        leader.kill()
        leader.wait()


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")
def test_a_tests_time_counts_the_processes_agent_code_started():
    """A worker that waits while a process it started spins: its own CPU-time limit never
    fires, so the grader adds up the time of the test's processes (design note 102):
    over the limit only with a stray's time counted, never for the worker's time alone
    (its own limit holds that to the tick); and a stray of an earlier test, stopped and
    waited for by the worker later, never counts in the next one, nor what it used
    before the next one's request while it was still ending."""
    import signal
    import time

    parent_code = (
        "import os, signal, time\n"
        "def again(*_):\n"  # the next test: wait for the last one's child, start another
        "    os.waitpid(-1, 0)\n"
        "    if os.fork() == 0:\n"
        "        started = time.process_time()\n"
        "        while time.process_time() - started < 0.1: pass\n"
        "        time.sleep(60)\n"
        "signal.signal(signal.SIGUSR1, again)\n"
        "if os.fork() == 0:\n"
        "    while True: pass\n"
        "while True: time.sleep(60)\n"
    )
    parent = subprocess.Popen([sys.executable, "-c", parent_code], start_new_session=True)
    worker = grader.Worker.__new__(grader.Worker)  # no slot: only the watch's own state
    try:
        worker.process, worker._cpu_limit = parent, 0.3
        worker._cpu_base = (isolation.process_cpu(parent.pid), {})
        assert worker._cpu_base[0] is not None
        deadline = time.monotonic() + 30

        def until(condition):
            while not condition():
                assert time.monotonic() < deadline, isolation.tree_cpu(parent.pid)
                time.sleep(0.05)

        until(lambda: sum(isolation.tree_cpu(parent.pid)[1].values()) >= 0.4)
        # A request sent while a stray runs on (an earlier test's, still ending): only what
        # it uses from then on counts.
        worker._cpu_base = isolation.tree_cpu(parent.pid)
        assert not worker._tree_over()
        until(worker._tree_over)
        own, strays = isolation.tree_cpu(parent.pid)
        assert sum(strays.values()) > 0 and own - worker._cpu_base[0] < 0.3  # alone: not over
        isolation.stop_strays(parent.pid)  # the test ends: its stray is stopped
        worker._cpu_base = (-10.0, {})  # the worker's own time far over the limit, no stray
        assert isolation.tree_cpu(parent.pid)[1] == {} and not worker._tree_over()
        worker._cpu_base = (isolation.process_cpu(parent.pid), {})  # the next test
        parent.send_signal(signal.SIGUSR1)  # waits for the spinner: its time is the parent's
        until(lambda: sum(isolation.tree_cpu(parent.pid)[1].values()) >= 0.05)
        assert not worker._tree_over()  # the spinner's 0.3 s were the last test's
    finally:
        isolation.stop_strays(parent.pid)
        parent.kill()
        parent.wait()


# -- the next test's request, sent while the grader judges ---------------------------------
def _analysis_request(name: str) -> dict:
    with open(os.path.join(ROOT, "test_cases", "q3", name), encoding="utf-8") as handle:
        data = json.load(handle)
    return {"kind": data["kind"], "payload": kinds.get(data["kind"]).payload(data)}


def _counting_sends(worker) -> list:
    sent: list = []
    send = worker._send

    def counted(request, deadline, timeout):
        sent.append(request["payload"]["function"])
        return send(request, deadline, timeout)

    worker._send = counted
    return sent


def test_a_request_sent_ahead_is_sent_once_and_answered_as_if_asked():
    first, second = _analysis_request("01-question3a.json"), _analysis_request("02-question3b.json")
    with grader.Worker(os.path.join(ROOT, "reference")) as worker:
        plain = worker.call(second, timeout=60)
        sent = _counting_sends(worker)
        worker.call(first, timeout=60, ahead=lambda: worker.send_ahead(second, 60))
        ahead = worker.call(second, timeout=60)
    assert sent == ["question3a", "question3b"]
    assert ahead["ok"] and ahead["result"] == plain["result"]


def test_a_request_sent_ahead_that_no_one_asks_for_is_dropped():
    first, second = _analysis_request("01-question3a.json"), _analysis_request("02-question3b.json")
    with grader.Worker(os.path.join(ROOT, "reference")) as worker:
        plain = worker.call(second, timeout=60)
        sent = _counting_sends(worker)
        worker.send_ahead(first, 60)
        answer = worker.call(second, timeout=60)
    assert sent == ["question3a", "question3b"]
    assert answer["ok"] and answer["result"] == plain["result"]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the tree watch is Linux's")
def test_a_dropped_request_sent_ahead_is_watched_as_an_asked_one(tmp_path):
    """A request sent ahead that no call asks for runs under the same watch: a process
    its agent code started, spinning while the worker waits, is stopped at the request's
    CPU limit, not at its clock's guard (here a minute)."""
    import shutil
    import time

    folder = tmp_path / "spinner"
    shutil.copytree(os.path.join(ROOT, "reference"), folder)
    analysis = folder / "analysis.py"
    text = analysis.read_text(encoding="utf-8")
    spin = (
        "def question3a():\n"
        "    import os, time\n"
        "    if os.fork() == 0:\n"
        "        while True: pass\n"
        "    time.sleep(120)\n"
    )
    analysis.write_text(text.replace("def question3a():\n", spin + "\n\ndef _old_3a():\n", 1))
    first, second = _analysis_request("01-question3a.json"), _analysis_request("02-question3b.json")
    with grader.Worker(str(folder)) as worker:
        assert worker.call(second, timeout=60)["ok"]  # started, its hello read
        if not worker.limits_cpu_time:
            pytest.skip("this worker does not limit its CPU time")
        worker.send_ahead(first, 60, cpu_s=0.5)
        started = time.monotonic()
        answer = worker.call(second, timeout=60)
        took = time.monotonic() - started
    assert answer["ok"], answer
    assert took < 20, took  # the spinner's 0.5 s of CPU time, not the minute's guard


def test_an_answer_that_came_in_time_counts_however_late_the_grader_looks():
    import time

    request = _analysis_request("01-question3a.json")
    with grader.Worker(os.path.join(ROOT, "reference")) as worker:
        worker.call(request, timeout=60)  # started, its hello read
        worker.send_ahead(request, 3.0)
        time.sleep(4.0)  # the grader judged the last test this long
        answer = worker.call(request, timeout=3.0)
    assert answer["ok"], answer


def test_a_grade_sends_each_request_once_and_decides_as_without_sending_ahead(monkeypatch):
    from autograder import discovery, grading

    questions = discovery.discover(os.path.join(ROOT, "test_cases"), ["q2", "q3"])
    options = grading.Options(os.path.join(ROOT, "reference"), pictures_dir=None)
    sends: list = []
    plain_send = grader.Worker._send

    def counted(self, request, deadline, timeout):
        sends.append(request["payload"]["function"])
        return plain_send(self, request, deadline, timeout)

    went_ahead: list = []
    plain_ahead = grader.Worker.send_ahead

    def counted_ahead(self, request, *args, **kwargs):
        plain_ahead(self, request, *args, **kwargs)
        if self._ahead is not None:
            went_ahead.append(request["payload"]["function"])

    monkeypatch.setattr(grader.Worker, "_send", counted)
    monkeypatch.setattr(grader.Worker, "send_ahead", counted_ahead)
    ahead = grading.grade(questions, options)
    assert went_ahead == [f"question3{letter}" for letter in "bcde"]  # q3's after the first
    asked = list(sends)
    monkeypatch.setattr(grader.Worker, "send_ahead", lambda self, *args, **kwargs: None)
    sends.clear()
    plain = grading.grade(questions, options)
    assert asked == sends  # the same requests, once each
    assert len(asked) == 6

    def verdicts(report):
        return [(t.id, t.passed, t.score, t.message) for q in report.questions for t in q.tests]

    assert verdicts(ahead) == verdicts(plain)
