OPENQASM 2.0;
qreg q[1048576];
qreg r[1];
