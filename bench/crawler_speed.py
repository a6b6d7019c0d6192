"""The crawler: actions per second of the environment, wall time of one live-learning
test, frames per second of the GIF rendering."""

import os
import random
import sys
import tempfile
import time

from _timing import ROOT, report, time_command

from environments.crawler import CrawlingRobotEnvironment

if __name__ == "__main__":
    env = CrawlingRobotEnvironment()
    rng = random.Random(0)
    count = 20000
    started = time.perf_counter()
    for _ in range(count):
        env.doAction(rng.choice(env.getPossibleActions(env.getCurrentState())))
    seconds = time.perf_counter() - started
    print(f"{'crawler environment, random actions':<52} {count / seconds:10,.0f} actions/s")
    started = time.perf_counter()
    for _ in range(2000):
        env.crawlingRobot.space.step(1 / 60)
    print(f"{'one pymunk space.step':<52} {(time.perf_counter() - started) / 2000 * 1e6:10.2f} us")

    test = os.path.join(ROOT, "test_cases", "q9", "02-live-forwards.json")
    median, best = time_command(
        [sys.executable, "autograder.py", "-t", test, "--student-dir", "reference"], repeat=3
    )
    report("grading one crawler_live test (6000 actions), wall", median, best)

    from environments import render

    with tempfile.TemporaryDirectory() as folder:
        film = render.CrawlerAnimation(os.path.join(folder, "c.gif"))
        robot = env.crawlingRobot
        robot.reset()
        started = time.perf_counter()
        for index in range(60):
            film.frame(robot, f"frame {index}")
        film.close()
        seconds = time.perf_counter() - started
    print(f"{'GIF rendering (artists updated in place)':<52} {60 / seconds:10.1f} frames/s")
