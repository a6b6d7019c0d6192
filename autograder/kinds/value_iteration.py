"""Value iteration on a gridworld: ``ValueIterationAgent`` (batch), and for the kinds
``async_value_iteration`` (an alias of this module in the registry) and
``prioritized_sweeping`` the asynchronous and prioritized-sweeping agents, which take
the same inputs (the test's ``agent.class`` says which).

Each checkpoint builds a fresh agent with its number of iterations on a fresh MDP, then
reads every state's value, every legal action's Q-value and the greedy action.
"""

from __future__ import annotations

from autograder import compare
from autograder.display import plural
from autograder.kinds import _common


def answer_schema() -> dict:
    return _common.checkpoints_answer(_common.READOUT)


def check(data: dict, where: str) -> None:
    gridworld = _common.check_gridworld(data["environment"], where)
    _common.check_states(
        data, set(gridworld.getStates()), where, legal=gridworld.getPossibleActions
    )


def payload(data: dict) -> dict:
    return {
        "environment": data["environment"],
        "agent": data["agent"],
        "iterations": [checkpoint["iterations"] for checkpoint in data["checkpoints"]],
    }


def work(payload: dict, ctx) -> dict:
    agent_spec = payload["agent"]
    cls = _common.load_agent_class(ctx, agent_spec["class"])
    discount = agent_spec["discount"]
    extra = [agent_spec["theta"]] if "theta" in agent_spec else []
    shown_extra = f", theta={agent_spec['theta']}" if extra else ""
    outputs = []
    for iterations in payload["iterations"]:
        mdp = _common.build_gridworld(payload["environment"])
        states = mdp.getStates()
        agent = ctx.call(
            f"constructing {cls.__name__}(mdp, discount={discount}, "
            f"iterations={iterations}{shown_extra})",
            cls,
            mdp,
            discount,
            iterations,
            *extra,
        )
        ctx.doing = f"reading the agent after {plural(iterations, 'iteration')}"
        outputs.append(_common.read_agent(agent, ctx, states, mdp.getPossibleActions))
    return {"checkpoints": outputs}


grade = _common.checkpoint_grader(
    payload,
    lambda position, checkpoint: f"after {plural(checkpoint['iterations'], 'iteration')}",
    details=("actual", "mismatches"),
)


def skeleton(data: dict) -> dict:
    """The test's inputs without its expectations (what ``generate`` fills in)."""
    return _common.checkpoint_inputs(data, "iterations")


def generate(data: dict, run) -> dict:
    """Fill in every checkpoint's expectations from the reference (``run(payload)``)."""
    outputs = run(payload(data))["checkpoints"]
    tolerance = compare.tolerance_of(data)
    for checkpoint, output in zip(data["checkpoints"], outputs):
        checkpoint.update(_common.expectations(output, tolerance))
    return data


def from_spec(spec: dict) -> dict:
    """A test's inputs from a generator spec: checkpoints may be plain iteration counts."""
    data = dict(spec)
    data["checkpoints"] = [
        cp if isinstance(cp, dict) else {"iterations": cp} for cp in data["checkpoints"]
    ]
    return data
