# The reset part of the paper's Table I controller: a first-order lag (corner 12.5 Hz, 78.54 rad/s,
# to 800 Hz) with partial reset gamma = 0.5, in parallel with its linear self at p = 0.5 (Sigma*_r).
# crest df deploy/elements/table1_lag.yaml --eval-hz 10,100,1000 --harmonics 7
A: [[-78.54]]
B: [[78.54]]
C: [[0.984375]]
D: [[0.015625]]
gamma: 0.5
p: 0.5
