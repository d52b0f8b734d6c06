OPENQASM 2.0;
include "qelib1.inc";
qreg q[1];
rz(1e999) q[0];
