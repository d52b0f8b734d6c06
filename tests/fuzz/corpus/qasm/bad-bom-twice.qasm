﻿OPENQASM 2.0;
// comment before the include
include "qelib1.inc";
qreg q[2]; // two
creg c[2];
/* block
comment */ h q[0];
cx q[0], q[1];
measure q -> c;
