OPENQASM 3.0;
include "stdgates.inc";
gate g(a) x0, x1 {
  rx(a ** 2) x0;
  cp(a / 3) x0, x1;
  gphase(-a);
}
qubit[2] q;
qubit r;
g(0.5) q[0], q[1];
ctrl @ g(tau / 4) r, q[0], q[1];
