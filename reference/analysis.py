# analysis.py -- reference answers (instructor-only; not in the handout)


def question2():
    answerDiscount = 0.9
    answerNoise = 0.0
    return answerDiscount, answerNoise


def question3a():
    return 0.3, 0.0, 0.0


def question3b():
    return 0.3, 0.2, 0.0


def question3c():
    return 0.9, 0.0, 0.0


def question3d():
    return 0.9, 0.2, 0.0


def question3e():
    return 0.9, 0.0, 1.0


def question8():
    return "NOT POSSIBLE"
