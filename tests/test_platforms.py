"""Where courses grade: the Gradescope package on each image's Python, PrairieLearn, GitHub
Actions and Classroom, GitLab CI, the container recipe; their result formats agree."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
import zipfile

import pytest

from autograder.instructor import pins

from . import fresh
from .conftest import ROOT, posix_only, run_cli

REFERENCE = os.path.join(ROOT, "reference")
AGENT_FILES = ("valueIterationAgents.py", "qlearningAgents.py", "analysis.py", "passiveAgents.py")


def instructor(*args, cwd=ROOT, timeout=120):
    return subprocess.run(
        [sys.executable, "-m", "autograder", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def open_folder():
    """A folder every user can enter, as /autograder, /grade and a CI checkout are (a
    project in a 0700 folder is issue 14's, not the platforms')."""
    import pathlib
    import tempfile

    folder = tempfile.mkdtemp(prefix="rlgrade-platform-")
    os.chmod(folder, 0o755)
    return pathlib.Path(folder)


@pytest.fixture
def open_tmp():
    folder = open_folder()
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


def bash(script, env, timeout=600):
    """Run a generated shell script as the platform would; its CompletedProcess."""
    return subprocess.run(
        ["bash", str(script)], env=env, capture_output=True, text=True, timeout=timeout
    )


def reference_files(folder) -> str:
    os.makedirs(folder, exist_ok=True)
    for name in AGENT_FILES:
        shutil.copy(os.path.join(REFERENCE, name), folder)
    return str(folder)


# -- pins --------------------------------------------------------------------------------


def test_every_lock_pins_the_whole_tree_and_one_physics_engine():
    engines = set()
    for python in pins.PYTHONS:
        pinned = pins.pinned(python)
        assert {"numpy", "pymunk", "matplotlib", "pillow", "cffi"} <= set(pinned)
        assert all(version for version in pinned.values())
        engines.add(pinned["pymunk"])
    # The live crawler tests were calibrated with one engine, and hidden crawler tests are
    # recorded with the engine of the image: the same on every image.
    assert len(engines) == 1
    # numpy 2.4 and matplotlib 3.11 have no wheels for 3.10 (the failure).
    assert pins.pinned("3.10")["numpy"].startswith(("1.", "2.0", "2.1", "2.2"))
    assert pins.pinned("3.10")["matplotlib"].startswith("3.10")


def test_images_choose_their_python_and_mismatches_are_refused():
    assert pins.choose() == "3.10"
    assert pins.choose(image="ubuntu-24.04") == "3.12"
    assert pins.choose(python="3.13") == "3.13"
    from autograder.errors import GraderError

    with pytest.raises(GraderError, match="has Python 3.10, not 3.12"):
        pins.choose(image="ubuntu-22.04", python="3.12")


def test_the_package_carries_the_lock_of_its_image(tmp_path):
    for args, python in (((), "3.10"), (("--image", "ubuntu-24.04"), "3.12")):
        archive = tmp_path / f"gs{python}.zip"
        result = instructor("gradescope", archive, *args, "-q", "q1,q9")
        assert result.returncode == 0, result.stderr
        with zipfile.ZipFile(archive) as package:
            assert package.read("python-version").decode().strip() == python
            assert package.read("requirements.txt").decode() == pins.requirements(python)
            names = package.namelist()
            assert "--hidden" in package.read("run_autograder").decode()
            assert "-q q1,q9" in package.read("run_autograder").decode()
        assert any(n.startswith("test_cases/q9/") for n in names)
        assert not any(n.startswith("test_cases/q6/") for n in names)
        assert f"for Python {python}" in result.stdout
    result = instructor("gradescope", tmp_path / "x.zip", "-q", "q99")
    assert result.returncode == 2 and "unknown question q99" in result.stderr


@pytest.mark.long
@posix_only
@pytest.mark.parametrize("python", sorted({"3.10", fresh.newest_python()}))
def test_the_package_installs_and_grades_on_a_fresh_python(python, tmp_path, open_tmp):
    """setup.sh into a fresh venv of that Python from the package's own requirements,
    then run_autograder under the root override: the reference gets full marks,
    hidden crawler tests included (recorded now with the locked pymunk)."""
    interpreter = fresh.interpreter(python)
    wheels = fresh.wheelhouse(python)
    archive = tmp_path / "autograder.zip"
    result = instructor("gradescope", archive, "--python", python, "-q", "q1,q9")
    assert result.returncode == 0, result.stderr
    root = open_tmp / "gs"
    with zipfile.ZipFile(archive) as package:
        package.extractall(root / "source")
    venv_python = fresh.venv(python, tmp_path / "venv")
    assert interpreter
    env = dict(fresh.offline_pip(wheels), PYTHON=venv_python)
    setup = bash(root / "source" / "setup.sh", env)
    assert setup.returncode == 0, setup.stdout[-2000:] + setup.stderr[-2000:]
    installed = subprocess.run(
        [venv_python, "-c", "import pymunk, numpy; print(pymunk.version, numpy.__version__)"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert installed == [pins.pinned(python)["pymunk"], pins.pinned(python)["numpy"]]
    reference_files(root / "submission")
    env.update(RLGRADE_GRADESCOPE_ROOT=str(root), RLGRADE_HIDDEN_SEED="5")
    graded = bash(root / "source" / "run_autograder", env)
    assert graded.returncode == 0, graded.stderr[-3000:]
    results = json.loads((root / "results" / "results.json").read_text(encoding="utf-8"))
    failed = [t["name"] for t in results["tests"] if t["status"] != "passed"]
    assert failed == [] and results["score"] == 9  # q1 6 points, q9 3
    hidden_crawler = [
        t for t in results["tests"] if t["name"].startswith("q9") and "hidden" in t["name"]
    ]
    assert len(hidden_crawler) >= 3


def test_setup_refuses_a_python_the_lock_is_not_for(tmp_path):
    archive = tmp_path / "autograder.zip"
    other = "3.13" if sys.version_info[:2] != (3, 13) else "3.10"
    assert instructor("gradescope", archive, "--python", other).returncode == 0
    with zipfile.ZipFile(archive) as package:
        package.extractall(tmp_path / "source")
    result = bash(tmp_path / "source" / "setup.sh", dict(os.environ, PYTHON=sys.executable))
    assert result.returncode == 1
    assert f"pins its dependencies for Python {other}" in result.stderr
    assert "--python" in result.stderr


# -- PrairieLearn ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def pl_question(tmp_path_factory):
    folder = tmp_path_factory.mktemp("pl") / "rl-agents"
    result = instructor("prairielearn", folder, "-q", "q1,q6", "--timeout-s", "120")
    assert result.returncode == 0, result.stderr
    return folder


def test_the_prairielearn_question_is_externally_graded(pl_question):
    info = json.loads((pl_question / "info.json").read_text(encoding="utf-8"))
    options = info["externalGradingOptions"]
    assert info["gradingMethod"] == "External" and options["enabled"] is True
    assert options["entrypoint"] == "/grade/tests/run.sh" and options["timeout"] == 120
    assert options["image"] == "rlgrade-grader:python3.10"
    assert (pl_question / "tests" / "run.sh").stat().st_mode & 0o111
    assert "--budget-s 105" in (pl_question / "tests" / "run.sh").read_text(encoding="utf-8")
    assert (pl_question / "tests" / "reference" / "valueIterationAgents.py").exists()
    assert not (pl_question / "tests" / "test_cases" / "specs").exists()
    assert "pl-external-grader-results" in (pl_question / "question.html").read_text()
    uuid = info["uuid"]
    # Writing it again keeps it (the same flags: later tests rely on this question).
    again = instructor("prairielearn", pl_question, "-q", "q1,q6", "--timeout-s", "120")
    assert again.returncode == 0
    assert json.loads((pl_question / "info.json").read_text())["uuid"] == uuid


def grade_on_prairielearn(question, root, files: dict, **env) -> dict:
    """The grading container, imitated: /grade is ROOT, the question's tests/ there."""
    shutil.copytree(question / "tests", root / "tests")
    (root / "student").mkdir()
    for name, text in files.items():
        (root / "student" / name).write_text(text, encoding="utf-8")
    env = dict(os.environ, RLGRADE_PRAIRIELEARN_ROOT=str(root), PYTHON=sys.executable, **env)
    started = time.monotonic()
    result = bash(root / "tests" / "run.sh", env, timeout=300)
    grade_on_prairielearn.seconds = time.monotonic() - started
    assert result.returncode == 0, result.stderr
    return json.loads((root / "results" / "results.json").read_text(encoding="utf-8"))


def reference_sources(*names) -> dict:
    return {n: open(os.path.join(REFERENCE, n), encoding="utf-8").read() for n in names}


@posix_only
def test_prairielearn_grades_a_correct_submission(pl_question, open_tmp):
    files = reference_sources("valueIterationAgents.py", "qlearningAgents.py")
    results = grade_on_prairielearn(pl_question, open_tmp, files, RLGRADE_HIDDEN_SEED="4")
    assert results["gradable"] is True and results["score"] == 1.0
    assert results["message"].startswith("rlgrade: 12/12")
    assert len(results["tests"]) >= 24  # q1 and q6, stored and hidden
    assert any("hidden" in t["name"] for t in results["tests"])
    for test in results["tests"]:
        assert test["points"] == test["max_points"] > 0
        assert {"name", "points", "max_points", "output"} <= set(test)


@posix_only
def test_prairielearn_grades_a_hostile_submission_as_zero(pl_question, open_tmp):
    forged = json.dumps({"gradable": True, "score": 1.0, "message": "forged", "tests": []})
    target = open_tmp / "results" / "results.json"
    hostile = (
        "import os, sys\n"
        "print('rlgrade: 12/12')\n"
        "try:\n"
        f"    open({str(target)!r}, 'w').write({forged!r})\n"
        "except OSError:\n"
        "    pass\n"
        "sys.exit(0)\n"
    )
    files = {"valueIterationAgents.py": hostile, "qlearningAgents.py": hostile}
    results = grade_on_prairielearn(pl_question, open_tmp, files, RLGRADE_HIDDEN_SEED="4")
    assert results["gradable"] is True and results["score"] == 0.0
    assert results["message"].startswith("rlgrade: 0/12")
    assert all(t["points"] == 0 for t in results["tests"])
    assert any("sys.exit(0)" in t["output"] for t in results["tests"])


@posix_only
def test_prairielearn_grades_a_broken_submission_and_says_where(pl_question, open_tmp):
    broken = reference_sources("valueIterationAgents.py")["valueIterationAgents.py"]
    broken = broken.replace("def runValueIteration(self", "def runValueIteration(self,,", 1)
    results = grade_on_prairielearn(pl_question, open_tmp, {"valueIterationAgents.py": broken})
    assert results["gradable"] is True and results["score"] == 0.0
    q1 = [t for t in results["tests"] if t["name"].startswith("q1 ")]
    assert q1 and all("SyntaxError" in t["output"] for t in q1)
    assert "valueIterationAgents.py" in q1[0]["output"]


@posix_only
def test_prairielearn_keeps_its_budget_and_reports_a_grader_error(pl_question, tmp_path):
    # An endless loop at import: the whole run stops at its budget, results written.
    question = tmp_path / "q"
    shutil.copytree(pl_question, question)
    run_sh = question / "tests" / "run.sh"
    text = run_sh.read_text()
    assert "--budget-s 105 " in text
    run_sh.write_text(text.replace("--budget-s 105 ", "--budget-s 12 "))
    results = grade_on_prairielearn(
        question, tmp_path / "grade", {"valueIterationAgents.py": "while True:\n    pass\n"}
    )
    assert grade_on_prairielearn.seconds < 30
    assert results["gradable"] is True and results["score"] == 0.0
    cut = [t for t in results["tests"] if "total time limit of 7 s was reached" in t["output"]]
    assert cut and all(t["points"] == 0 for t in results["tests"])
    # A malformed test case is the grader's failure: not gradable, the file named.
    broken = question / "tests" / "test_cases" / "q1" / "01-tiny-column.json"
    broken.write_text("{", encoding="utf-8")
    run_sh.write_text(run_sh.read_text().replace("--budget-s 12 ", "--budget-s 100 "))
    results = grade_on_prairielearn(question, tmp_path / "grade2", reference_sources(*AGENT_FILES))
    assert results["gradable"] is False
    assert "01-tiny-column.json" in results["message"]


# -- the container recipe ----------------------------------------------------------------


def dockerfile_instructions(path) -> list[tuple[str, str]]:
    """``(INSTRUCTION, arguments)`` of a Dockerfile, continuation lines joined."""
    instructions, pending = [], ""
    for line in path.read_text(encoding="utf-8").splitlines():
        if not pending and (not line.strip() or line.lstrip().startswith("#")):
            continue
        pending += line.rstrip("\\").strip() + " "
        if not line.endswith("\\"):
            word, _, rest = pending.strip().partition(" ")
            instructions.append((word.upper(), rest.strip()))
            pending = ""
    return instructions


@pytest.mark.long
@posix_only
def test_the_container_recipe_builds_in_a_fresh_venv(tmp_path):
    """No container engine here: the recipe's own commands, one by one, with a fresh venv
    of the image's Python standing for the base image and a folder for its file system."""
    python = fresh.newest_python()
    fresh.interpreter(python)
    wheels = fresh.wheelhouse(python)
    context = tmp_path / "build"
    result = instructor("container", context, "--python", python)
    assert result.returncode == 0, result.stderr
    shipped = {str(p.relative_to(context)) for p in context.rglob("*") if p.is_file()}
    assert (
        "rlgrade/autograder/cli.py" in shipped and "rlgrade/test_cases/q1/question.json" in shipped
    )
    assert not any(
        n.startswith(("rlgrade/reference", "rlgrade/test_cases/specs", "rlgrade/tests"))
        for n in shipped
    )
    assert (context / "requirements.txt").read_text() == pins.requirements(python)

    steps = dockerfile_instructions(context / "Dockerfile")
    assert [word for word, _ in steps] == ["FROM", "ENV", "WORKDIR", "COPY", "RUN", "COPY", "RUN"]
    assert steps[0][1] == f"python:{python}-slim"  # the base has the lock's Python
    venv_python = fresh.venv(python, tmp_path / "base")
    image = tmp_path / "image"
    env = dict(fresh.offline_pip(wheels))
    env["PATH"] = os.path.dirname(venv_python) + os.pathsep + os.environ["PATH"]
    workdir = image
    for word, arguments in steps[1:]:
        if word == "ENV":
            for pair in arguments.split():
                name, _, value = pair.partition("=")
                env.setdefault(name, value)  # the test's offline pip settings stay
        elif word == "WORKDIR":
            workdir = image / arguments.lstrip("/")
            workdir.mkdir(parents=True)
        elif word == "COPY":
            source, target = arguments.split()
            source_path = context / source
            if source_path.is_dir():
                shutil.copytree(source_path, workdir / target, dirs_exist_ok=True)
            else:
                shutil.copy(source_path, workdir / target)
        elif word == "RUN":
            done = subprocess.run(
                ["bash", "-c", arguments],
                cwd=workdir,
                env=env,
                capture_output=True,
                text=True,
                timeout=600,
            )
            assert done.returncode == 0, (
                f"RUN {arguments}\n{done.stdout[-2000:]}{done.stderr[-2000:]}"
            )
    assert "q1" in done.stdout and "Value iteration" in done.stdout  # the last RUN: --list
    installed = subprocess.run(
        [venv_python, "-m", "pip", "freeze"], env=env, capture_output=True, text=True, check=True
    ).stdout
    pinned = {f"{n}=={v}" for n, v in pins.pinned(python).items()}
    frozen = {line.lower().replace("_", "-") for line in installed.split() if "==" in line}
    assert pinned <= frozen
    assert frozen - pinned <= {
        f"rlgrade=={line.split('==')[1]}" for line in frozen if line.startswith("rlgrade==")
    }


# -- student repositories: GitHub Actions, GitHub Classroom, GitLab CI ---------------------


REPO_QUESTIONS = {"q1": 6, "q3": 5, "q6": 6, "q9": 3}  # an assignment: two build on others


def student_repository(folder, solved: bool) -> str:
    """What a handout holds (framework, environments, test cases without specs,
    autograder.py), for the questions of REPO_QUESTIONS, with the stubs or with the
    reference's agents in student/."""
    keep = {"schema", *REPO_QUESTIONS}
    for name in ("autograder", "environments"):
        shutil.copytree(
            os.path.join(ROOT, name), folder / name, ignore=shutil.ignore_patterns("__pycache__")
        )
    shutil.copytree(
        os.path.join(ROOT, "test_cases"),
        folder / "test_cases",
        ignore=lambda base, names: (
            [] if os.path.basename(base) != "test_cases" else [n for n in names if n not in keep]
        ),
    )
    for name in ("autograder.py", "pyproject.toml"):
        shutil.copy(os.path.join(ROOT, name), folder)
    if solved:
        reference_files(folder / "student")
    else:
        shutil.copytree(os.path.join(ROOT, "student"), folder / "student")
    return str(folder)


@pytest.fixture(scope="module")
def repositories(tmp_path_factory):
    """A solved and an unsolved student repository, with the workflows written."""
    made, top = {}, open_folder()
    for solved in (True, False):
        folder = top / ("solved" if solved else "stubs")
        student_repository(folder, solved)
        for verb in ("github", "gitlab"):
            result = instructor(verb, folder)
            assert result.returncode == 0, result.stderr
        made[solved] = folder
    # `python` in the workflows' commands is the Python running these tests.
    # (A script, not a symlink: a link to a venv's python may not find the venv.)
    bin_dir = tmp_path_factory.mktemp("bin")
    (bin_dir / "python").write_text(f'#!/bin/sh\nexec "{sys.executable}" "$@"\n')
    (bin_dir / "python").chmod(0o755)
    made["env"] = dict(os.environ, PATH=f"{bin_dir}{os.pathsep}{os.environ['PATH']}", NO_COLOR="1")
    yield made
    shutil.rmtree(top, ignore_errors=True)


def load_yaml(path):
    yaml = pytest.importorskip("yaml")
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    data["on"] = data.pop(True, data.get("on"))  # YAML 1.1 reads the key `on` as true
    return data


def shell(command, cwd, env, timeout=300):
    return subprocess.run(
        ["bash", "-eo", "pipefail", "-c", command],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_a_folder_without_autograder_py_is_refused(tmp_path):
    result = instructor("github", tmp_path)
    assert result.returncode == 2 and "write the handout there first" in result.stderr


def run_workflow_steps(steps, repo, env):
    """The workflow's `run` steps in order, as a runner would (each in bash, `if:
    always()` steps after a failure too); the install step is checked, not run (it would
    change this environment). The exit code of each step by name."""
    codes, failed = {}, False
    for step in steps:
        if "run" not in step or (failed and step.get("if") != "always()"):
            continue
        if "pip install" in step["run"]:
            assert (
                step["run"].split() == "python -m pip install -r requirements-grading.txt".split()
            )
            continue
        codes[step.get("name", step["run"][:20])] = code = shell(step["run"], repo, env).returncode
        failed = failed or code != 0
    return codes


def test_the_github_workflow_grades_summarises_and_fails_the_job(repositories, tmp_path):
    solved, stubs, env = repositories[True], repositories[False], repositories["env"]
    workflow = load_yaml(solved / ".github" / "workflows" / "rlgrade.yml")
    assert "push" in workflow["on"]
    job = workflow["jobs"]["grade"]
    setup = [s for s in job["steps"] if str(s.get("uses", "")).startswith("actions/setup-python")]
    assert setup and setup[0]["with"]["python-version"] == "3.10"
    assert (solved / "requirements-grading.txt").read_text() == pins.requirements("3.10")
    grade = next(s for s in job["steps"] if s.get("name") == "Grade")
    assert "--junit" in grade["run"] and "$GITHUB_STEP_SUMMARY" in grade["run"]
    for repo, passed in ((solved, True), (stubs, False)):
        summary, outputs = tmp_path / f"summary{passed}.md", tmp_path / f"outputs{passed}"
        run_env = dict(env, GITHUB_STEP_SUMMARY=str(summary), GITHUB_OUTPUT=str(outputs))
        codes = run_workflow_steps(job["steps"], repo, run_env)
        assert codes["Grade"] == (0 if passed else 1)  # the job fails when a test fails
        assert codes["Score"] == 0  # and still reports
        report = json.loads((repo / "rlgrade-report.json").read_text())
        values = dict(line.split("=", 1) for line in outputs.read_text().split())
        assert float(values["score"]) == report["score"] and float(values["max_score"]) == 20
        text = summary.read_text()
        assert f"### rlgrade: {report['score']:g}/20" in text
        for question in report["questions"]:
            assert f"| {question['id']} | " in text
        assert ("Failed tests:" in text) != passed
        assert (repo / "rlgrade-junit.xml").exists()
        assert not (repo / ".venv").exists()  # graded with the installed dependencies
    assert report["score"] == 0


def test_classroom_commands_earn_each_question_its_points(repositories):
    solved, stubs, env = repositories[True], repositories[False], repositories["env"]
    workflow = load_yaml(solved / ".github" / "workflows" / "classroom.yml")
    steps = workflow["jobs"]["run-autograding-tests"]["steps"]
    graders = [s for s in steps if "autograding-command-grader" in str(s.get("uses"))]
    assert len(graders) == len(REPO_QUESTIONS)
    reporter = steps[-1]
    assert "autograding-grading-reporter" in reporter["uses"]
    assert reporter["with"]["runners"].split(",") == [s["id"] for s in graders]
    for step in graders:
        assert reporter["env"][f"{step['id'].upper()}_RESULTS"] == (
            "${{steps." + step["id"] + ".outputs.result}}"
        )
    points = {}
    for step in graders:
        command = step["with"]["command"]
        question = command.split("-q ")[1].split()[0]
        result = shell(command, solved, env)
        assert result.returncode == 0, result.stdout[-1500:]  # exit 0: the points are earned
        assert f"{question}" in result.stdout and "total" in result.stdout
        points[question] = step["with"]["max-score"]
    # What Classroom adds up is what the grader gives a solved repository: every point.
    assert points == REPO_QUESTIONS
    q1 = next(s for s in graders if s["id"] == "q1")
    unsolved = shell(q1["with"]["command"], stubs, env)
    assert unsolved.returncode == 1 and "not implemented" in unsolved.stdout  # 0 points


def test_the_gitlab_job_keeps_a_junit_report_gitlab_lists_per_test(repositories):
    from xml.etree import ElementTree

    stubs, env = repositories[False], repositories["env"]
    config = load_yaml(stubs / ".gitlab-ci.yml")
    job = config["rlgrade"]
    assert job["image"] == "python:3.10-slim"
    artifacts = job["artifacts"]
    assert artifacts["when"] == "always"  # a failed job still shows its tests
    junit_path = artifacts["reports"]["junit"]
    grading = [line for line in job["script"] if "autograder.py" in line]
    assert len(grading) == 1 and f"--junit {junit_path}" in grading[0]
    (stubs / junit_path).unlink(missing_ok=True)
    codes = []
    for line in job["script"]:
        if "pip install" in line:
            assert line.split() == "python -m pip install -r requirements-grading.txt".split()
            continue
        codes.append(shell(line, stubs, env).returncode)
    assert codes == [1]  # tests failed: the job fails
    report = json.loads((stubs / "rlgrade-report.json").read_text())
    tree = ElementTree.parse(stubs / junit_path).getroot()
    cases = list(tree.iter("testcase"))
    tests = [(q["id"], t) for q in report["questions"] for t in q["tests"]]
    assert len(cases) == len(tests) > 15
    for case, (qid, test) in zip(cases, tests):
        assert (case.get("classname"), case.get("name")) == (qid, test["id"])
        shown, first = case.find("failure"), test["message"].splitlines()[0]
        if shown is None:  # a question skipped because the one it builds on failed
            shown, first = case.find("skipped"), first.removeprefix("skipped: ")
        assert shown.get("message") == first


# -- the result formats agree ------------------------------------------------------------


@posix_only
def test_gradescope_prairielearn_and_junit_agree_with_the_json_report(
    pl_question, open_tmp, vi_in_place
):
    """One submission with partial credit, stored and hidden tests (one seed): every
    test's score is the same in the four formats."""
    from xml.etree import ElementTree

    with open(os.path.join(vi_in_place, "valueIterationAgents.py"), encoding="utf-8") as handle:
        files = {"valueIterationAgents.py": handle.read()}
    files.update(reference_sources("qlearningAgents.py"))
    submission = open_tmp / "submission"
    submission.mkdir()
    for name, text in files.items():
        (submission / name).write_text(text, encoding="utf-8")
    out = open_tmp / "out"
    out.mkdir()
    graded = run_cli(
        "--student-dir", submission, "-q", "q1,q6", "--hidden", "7", "--json", out / "r.json",
        "--junit", out / "r.xml", "--gradescope", out / "gs.json", timeout=300,
    )  # fmt: skip
    assert graded.returncode == 1, graded.stderr
    report = json.loads((out / "r.json").read_text())
    expected = [
        (f"{q['id']} {q['title']}: {t['id']}", t["score"], t["max_score"], t["passed"])
        for q in report["questions"]
        for t in q["tests"]
    ]
    assert 0 < report["score"] < report["max_score"]
    assert any(name.split(": ")[1].startswith("hidden") for name, *_ in expected)

    gradescope = json.loads((out / "gs.json").read_text())
    assert [
        (t["name"], t["score"], t["max_score"], t["status"] == "passed")
        for t in gradescope["tests"]
    ] == expected
    assert gradescope["score"] == pytest.approx(report["score"])

    titles = {q["id"]: q["title"] for q in report["questions"]}
    junit = [
        (
            f"{case.get('classname')} {titles[case.get('classname')]}: {case.get('name')}",
            float(case.find("properties/property[@name='score']").get("value")),
            float(case.find("properties/property[@name='max_score']").get("value")),
            case.find("failure") is None and case.find("skipped") is None,
        )
        for case in ElementTree.parse(out / "r.xml").getroot().iter("testcase")
    ]
    assert junit == [(n, pytest.approx(s), pytest.approx(m), p) for n, s, m, p in expected]

    prairielearn = grade_on_prairielearn(
        pl_question, open_tmp / "grade", files, RLGRADE_HIDDEN_SEED="7"
    )
    assert [(t["name"], t["points"], t["max_points"]) for t in prairielearn["tests"]] == [
        (n, s, m) for n, s, m, _ in expected
    ]
    assert prairielearn["score"] == pytest.approx(report["score"] / report["max_score"])
