OPENQASM 2.0;
include "qelib1.inc";
qreg q[2];
h q;
/* oracle for |11> */
cz q[0], q[1];
/* diffusion */
h q; x q; cz q[0], q[1]; x q; h q;
