OPENQASM 2.0;
qreg q[40];
qreg r[40];
