# The Clegg integrator: an integrator whose state resets to zero when its input crosses zero.
# Its describing function is (1 + j 4/pi) / (j w): 1.618 / w in magnitude, -38.15 deg at every
# frequency (52 deg less lag than the integrator). crest df deploy/elements/clegg.yaml --eval-hz 1,10
A: [[0]]
B: [[1]]
C: [[1]]
D: [[0]]
gamma: 0        # the state after a reset: gamma times the state before
