OPENQASM 2.0;
include "qelib1.inc";
gate a q { a q; }
qreg r[1];
a r[0];
