OPENQASM 3.0;
include "stdgates.inc";
const int n = 4;
qubit[n] q;
def qft(qubit[4] r) {
  for int i in [n - 1:-1:0] {
    h r[i];
    for int j in [0:i - 1] { cp(pi / 2 ** (i - j)) r[j], r[i]; }
  }
  for int i in [0:n / 2 - 1] { swap r[i], r[n - 1 - i]; }
}
qft(q);
def fact(int n) -> int { if (n <= 1) { return 1; } return n * fact(n - 1); }
rz(fact(5)) q[0];
let both = q[0:1] ++ q[{3}];
switch (fact(3)) { case 6 { x both; } default { y both; } }
negctrl @ ctrl(2) @ inv @ pow(0.5) @ rx(0.3) q[3], q[0], q[1], q[2];
