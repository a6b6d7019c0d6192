"""The reference's value iteration on a 50 x 50 open grid, 100 iterations."""

from _timing import ROOT, report, time_function

from environments.gridworld import Gridworld
from environments.loading import load_agent_module

if __name__ == "__main__":
    rows = ["S" + " _" * 49] + ["_ " * 49 + "_"] * 48 + ["_ " * 49 + "10"]
    agent_class = load_agent_module(f"{ROOT}/reference", "valueIterationAgents").ValueIterationAgent

    def run():
        agent_class(Gridworld(rows, noise=0.2), 0.9, 100)

    median, best = time_function(run, repeat=5)
    report("reference value iteration, 50 x 50 open grid, 100 it.", median, best)
