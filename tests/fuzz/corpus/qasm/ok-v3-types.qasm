include "stdgates.inc";
const angle[8] k = pi / 2;
const float[32] w = 0.1;
gate g(t) a { rz(t * 0.5 + k) a; }
def f(qubit r, float[16] x) -> float[32] { rz(x + w) r; return 2 * w; }
qubit[2] q;
bit c;
angle[4] b = 9 * (pi / 8);
rz(b << 2) q[0];
rz(float(b) * 0.5) q[1];
g(f(q[1], 1000.3)) q[0];
c = measure q[0];
int m = 7 / (int(c) + 1);
