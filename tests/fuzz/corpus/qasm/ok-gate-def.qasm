OPENQASM 2.0;
include "qelib1.inc";
// a user gate with parameters, calling library gates
gate rot(theta, phi) a, b {
  rz(phi) a;
  cx a, b;
  ry(theta/2) b;
  u3(-theta, sin(phi)^2, ln(2)) a;
}
qreg q[3];
creg c[3];
rot(pi/3, 0.25) q[0], q[1];
rot(-2*pi, 1e-3) q[1], q[2];
barrier q;
ccx q[0], q[1], q[2];
measure q[2] -> c[2];
if (c == 4) x q[0];
reset q[1];
