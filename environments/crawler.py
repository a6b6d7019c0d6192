"""The crawler robot, simulated with pymunk, and its environment.

A box-shaped body rests on flat ground. At its front-top corner an arm turns at the
shoulder; at the arm's tip a hand turns at the elbow. The agent commands bucket angles:
the state is ``(armBucket, handBucket)``, the actions ``'arm-up' 'arm-down' 'hand-up'
'hand-down'`` (fewer at the limits). One action moves one bucket and simulates a fixed
number of physics substeps; the reward is the body's forward displacement during the
action, in world units (the body is 80 units long; gravity is 980 units/s^2, so a unit
is roughly a centimetre).

Every parameter below was chosen for a reason, given beside it. The simulation has no
randomness: the same actions from a reset give the same trajectory on one machine.
pymunk is imported only when a robot is built, so the state space (used to grade
recorded transitions) needs no physics engine at all.

Run ``python -m environments.crawler --help`` for the runner.
"""

from __future__ import annotations

import math

ACTIONS = ("arm-up", "arm-down", "hand-up", "hand-down")

# -- the world ---------------------------------------------------------------------------
GRAVITY = 980.0  # units/s^2 downwards: with a unit ~ 1 cm, earth's gravity
DT = 1.0 / 60.0  # s per substep; smaller steps cost more, larger ones let the hand sink in
ITERATIONS = 20  # solver iterations: with 5 the gripping hand jittered visibly
GROUND_HALF_LENGTH = 1e7  # a short ground ran out under a robot crawling backwards for hours
GROUND_FRICTION = 1.0
# -- the robot ---------------------------------------------------------------------------
BODY_SIZE = (80.0, 40.0)
BODY_MASS = 4.0
BODY_FRICTION = 0.5  # lower let the body keep sliding after each stroke
ARM_LENGTH, HAND_LENGTH = 60.0, 40.0
LIMB_RADIUS = 3.0
ARM_MASS, HAND_MASS = 0.4, 0.2
LIMB_FRICTION = 3.0  # the hand must grip the ground to drag the body forward
GROUP = 1  # body, arm and hand share a collision group: they never collide with each other
# -- the drive: a P-controller sets each joint motor's rate every substep ----------------
GAIN = 12.0  # 1/s: rate = -clip(GAIN * (target - relative angle), -MAX_RATE, MAX_RATE)
MAX_RATE = 1.5  # rad/s: faster motors kicked the robot into the air
ARM_MAX_FORCE = 6e5  # weaker torque could not lift the body on the arm
HAND_MAX_FORCE = 3e5
# Springs instead of motors sagged a whole bucket under load, or flipped the body when
# stiff enough not to sag.
# -- actions -----------------------------------------------------------------------------
ARM_BUCKETS = 7  # arm from -30 to +30 degrees
HAND_BUCKETS = 9  # hand from -150 to 0 degrees: with the classic 9 x 13 grid and gamma 0.8,
# Q-learning settled on a slow gait; 7 x 9 with gamma 0.9 learns a good one
ARM_RANGE = (math.radians(-30.0), math.radians(30.0))
HAND_RANGE = (math.radians(-150.0), math.radians(0.0))
# Substeps per action, fixed (not "until settled", which makes cost and results depend on
# the path): ceil(largest bucket width / MAX_RATE / DT) + 10 = ceil(0.327 / 1.5 * 60) + 10.
SUBSTEPS = 24
SETTLE_SUBSTEPS = 120  # after a reset, at the middle buckets


def physics_version() -> str:
    """The physics engine that computes the rewards: the same seed gives the same run on
    one machine with one version, and a different one after pymunk (or the Chipmunk it
    bundles) changes, so recordings name it."""
    import pymunk

    return f"pymunk {pymunk.version} (Chipmunk {pymunk.chipmunk_version.split('-')[0]})"


def bucket_angles(low: float, high: float, count: int) -> list[float]:
    return [low + (high - low) * i / (count - 1) for i in range(count)]


class CrawlerStateSpace:
    """The crawler's states and legal actions, without any physics."""

    def __init__(self, arm_buckets: int = ARM_BUCKETS, hand_buckets: int = HAND_BUCKETS):
        self.arm_buckets = arm_buckets
        self.hand_buckets = hand_buckets
        # Every state's legal actions and successors, computed once: agents ask for the
        # legal actions several times per step (one tuple, shared: it cannot change).
        self._legal = {state: self._actions_of(state) for state in self.getStates()}
        self._next = {
            (state, action): self._successor(state, action)
            for state, actions in self._legal.items()
            for action in actions
        }

    def getStates(self):
        return [(a, h) for a in range(self.arm_buckets) for h in range(self.hand_buckets)]

    def getPossibleActions(self, state):
        try:
            return self._legal[state]
        except (KeyError, TypeError):  # not a state of this space (or unhashable)
            return self._actions_of(state)

    def _actions_of(self, state):
        arm, hand = state
        actions = []
        if arm < self.arm_buckets - 1:
            actions.append("arm-up")
        if arm > 0:
            actions.append("arm-down")
        if hand < self.hand_buckets - 1:
            actions.append("hand-up")
        if hand > 0:
            actions.append("hand-down")
        return tuple(actions)

    def next_state(self, state, action):
        if type(action) is str:
            successor = self._next.get((state, action))
            if successor is not None:
                return successor
        if action not in self.getPossibleActions(state):
            raise ValueError(f"{action!r} is not a legal action in state {state!r}")
        return self._successor(state, action)

    @staticmethod
    def _successor(state, action):
        arm, hand = state
        if action == "arm-up":
            return (arm + 1, hand)
        if action == "arm-down":
            return (arm - 1, hand)
        if action == "hand-up":
            return (arm, hand + 1)
        return (arm, hand - 1)

    def start_state(self):
        return (self.arm_buckets // 2, self.hand_buckets // 2)


class CrawlingRobot:
    """The physical robot. ``command(state)`` drives the joints towards that state's
    bucket angles for SUBSTEPS substeps and returns the body's displacement."""

    def __init__(self, space_of_states: CrawlerStateSpace | None = None):
        self.states = space_of_states or CrawlerStateSpace()
        self.arm_angles = bucket_angles(*ARM_RANGE, self.states.arm_buckets)
        self.hand_angles = bucket_angles(*HAND_RANGE, self.states.hand_buckets)
        self.reset()

    def reset(self) -> None:
        """Rebuild the world at the middle buckets and let it settle.

        Rebuilding, not restoring a copy: pymunk caches contact impulses, so a copied
        or unpickled space continues differently from a fresh one."""
        self.state = self.states.start_state()
        self._build()
        self._drive(SETTLE_SUBSTEPS)
        self.steps = 0

    def _build(self) -> None:
        import pymunk

        self.close()

        space = pymunk.Space(threaded=False)
        space.gravity = (0.0, -GRAVITY)
        space.iterations = ITERATIONS
        ground = pymunk.Segment(
            space.static_body, (-GROUND_HALF_LENGTH, -2.0), (GROUND_HALF_LENGTH, -2.0), 2.0
        )
        ground.friction = GROUND_FRICTION
        space.add(ground)
        width, height = BODY_SIZE
        arm_angle = self.arm_angles[self.state[0]]
        hand_angle = arm_angle + self.hand_angles[self.state[1]]
        body = pymunk.Body(BODY_MASS, pymunk.moment_for_box(BODY_MASS, BODY_SIZE))
        body.position = (0.0, height / 2 + 20.0)
        box = pymunk.Poly.create_box(body, BODY_SIZE)
        box.friction = BODY_FRICTION
        shoulder = body.local_to_world((width / 2, height / 2))
        arm = self._limb(pymunk, shoulder, arm_angle, ARM_LENGTH, ARM_MASS)
        elbow = arm.local_to_world((ARM_LENGTH, 0.0))
        hand = self._limb(pymunk, elbow, hand_angle, HAND_LENGTH, HAND_MASS)
        box.filter = pymunk.ShapeFilter(group=GROUP)
        space.add(body, box)
        for limb in (arm, hand):
            space.add(limb, *limb.shapes)
        shoulder_motor = pymunk.SimpleMotor(body, arm, 0.0)
        shoulder_motor.max_force = ARM_MAX_FORCE
        elbow_motor = pymunk.SimpleMotor(arm, hand, 0.0)
        elbow_motor.max_force = HAND_MAX_FORCE
        space.add(
            pymunk.PivotJoint(body, arm, shoulder),
            pymunk.PivotJoint(arm, hand, elbow),
            shoulder_motor,
            elbow_motor,
        )
        self.space, self.body, self.arm, self.hand = space, body, arm, hand
        self._motors = (shoulder_motor, elbow_motor)
        self._fast = False  # the C handles change with every rebuild
        self._rates: tuple = (None, None)  # the motors' rates as last set by _drive_fast

    def close(self) -> None:
        """Take the world apart while all of it lives: constraints, shapes (the ground's
        too) and bodies leave the space, so pymunk's finalizers, in whatever order the
        collector runs them, find no part of the world pointing at a freed one. The
        robot is not driven again. (A rebuild closes the world it replaces.)"""
        space = self.__dict__.pop("space", None)
        self.__dict__.pop("_fast", None)  # C handles into that world: never used again
        if space is None:
            return
        space.remove(*space.constraints)
        space.remove(*space.shapes)
        space.remove(*space.bodies)

    @staticmethod
    def _limb(pymunk, origin, angle, length, mass):
        limb = pymunk.Body(mass, pymunk.moment_for_segment(mass, (0, 0), (length, 0), LIMB_RADIUS))
        limb.position = origin
        limb.angle = angle
        shape = pymunk.Segment(limb, (0, 0), (length, 0), LIMB_RADIUS)
        shape.friction = LIMB_FRICTION
        shape.filter = pymunk.ShapeFilter(group=GROUP)
        limb._shape = shape  # keep a reference next to the body
        return limb

    def _drive(self, substeps: int) -> None:
        """Run the P-controllers and the physics for ``substeps`` steps of DT."""
        fast = _fast_calls(self)
        if fast is not None:
            return self._drive_fast(substeps, *fast)
        arm_target = self.arm_angles[self.state[0]]
        hand_target = self.hand_angles[self.state[1]]
        body, arm, hand = self.body, self.arm, self.hand
        shoulder, elbow = self._motors
        step = self.space.step
        gain, top = GAIN, MAX_RATE
        for _ in range(substeps):
            body_angle = body.angle
            arm_angle = arm.angle
            error = gain * (arm_target - (arm_angle - body_angle))
            shoulder.rate = -(top if error > top else -top if error < -top else error)
            error = gain * (hand_target - (hand.angle - arm_angle))
            elbow.rate = -(top if error > top else -top if error < -top else error)
            step(DT)

    def _drive_fast(self, substeps, angle, set_rate, step, handles) -> None:
        """The same loop through Chipmunk's C functions, without pymunk's Python layer
        around each call (three times fewer microseconds per substep; same numbers)."""
        body, arm, hand, shoulder, elbow, space = handles
        arm_target = self.arm_angles[self.state[0]]
        hand_target = self.hand_angles[self.state[1]]
        gain, top = GAIN, MAX_RATE
        # A rate equal to the one the motor has is not set again (a saturated joint keeps
        # +-MAX_RATE for many substeps): setting it only wakes the bodies, which matters
        # only where sleeping is enabled, and this space never sleeps. Zero is always set.
        shoulder_rate, elbow_rate = self._rates
        for _ in range(substeps):
            arm_angle = angle(arm)
            error = gain * (arm_target - (arm_angle - angle(body)))
            rate = -(top if error > top else -top if error < -top else error)
            if rate != shoulder_rate or not rate:
                set_rate(shoulder, rate)
                shoulder_rate = rate
            error = gain * (hand_target - (angle(hand) - arm_angle))
            rate = -(top if error > top else -top if error < -top else error)
            if rate != elbow_rate or not rate:
                set_rate(elbow, rate)
                elbow_rate = rate
            step(space, DT)
        self._rates = (shoulder_rate, elbow_rate)

    def command(self, state, frames: int = 0, on_frame=None) -> float:
        """Drive to ``state``'s bucket angles for one action; the body's displacement.

        With ``frames`` and ``on_frame`` (for pictures), ``on_frame(robot)`` is called
        that many times during the action, at even intervals."""
        self.state = state
        before = self.body.position.x
        if frames and on_frame is not None:
            done = 0
            for index in range(1, frames + 1):
                until = SUBSTEPS * index // frames
                self._drive(until - done)
                done = until
                on_frame(self)
        else:
            self._drive(SUBSTEPS)
        self.steps += 1
        return self.body.position.x - before

    # -- for pictures and checks ---------------------------------------------------------
    def body_corners(self):
        width, height = BODY_SIZE
        local = [
            (-width / 2, -height / 2),
            (width / 2, -height / 2),
            (width / 2, height / 2),
            (-width / 2, height / 2),
        ]
        return [tuple(self.body.local_to_world(p)) for p in local]

    def limb_points(self):
        shoulder = self.arm.local_to_world((0, 0))
        elbow = self.arm.local_to_world((ARM_LENGTH, 0))
        tip = self.hand.local_to_world((HAND_LENGTH, 0))
        return [tuple(shoulder), tuple(elbow), tuple(tip)]

    @property
    def x(self) -> float:
        return self.body.position.x

    @property
    def tilt(self) -> float:
        return self.body.angle

    def speeds(self):
        return (abs(self.body.velocity), abs(self.body.angular_velocity))


def _fast_calls(robot):
    """Chipmunk's C entry points and the robot's handles, where this pymunk has them
    (it keeps them in private attributes); None to use the public API instead."""
    cached = getattr(robot, "_fast", False)
    if cached is not False:
        return cached
    try:
        from pymunk._chipmunk_cffi import lib

        shoulder, elbow = robot._motors
        handles = (
            robot.body._body,
            robot.arm._body,
            robot.hand._body,
            shoulder._constraint,
            elbow._constraint,
            robot.space._space,
        )
        robot._fast = (lib.cpBodyGetAngle, lib.cpSimpleMotorSetRate, lib.cpSpaceStep, handles)
    except (ImportError, AttributeError):
        robot._fast = None
    return robot._fast


class CrawlingRobotEnvironment:
    """The crawler as an environment in the classic API.

    ``invert_reward`` negates every reward, so that an agent maximising it learns to
    crawl backwards.
    """

    def __init__(self, robot: CrawlingRobot | None = None, invert_reward: bool = False):
        self.crawlingRobot = robot or CrawlingRobot()
        self.invert_reward = invert_reward
        self.states = self.crawlingRobot.states
        self.state = self.crawlingRobot.state

    def getCurrentState(self):
        return self.state

    def getPossibleActions(self, state):
        return self.states.getPossibleActions(state)

    def doAction(self, action):
        nextState = self.states.next_state(self.state, action)
        reward = self.crawlingRobot.command(nextState)
        if self.invert_reward:
            reward = -reward
        self.state = nextState
        return nextState, reward

    def reset(self):
        self.crawlingRobot.reset()
        self.state = self.crawlingRobot.state

    def isTerminal(self):
        return False


if __name__ == "__main__":
    from environments.crawler_runner import main

    raise SystemExit(main())
