// Grover search over 3 qubits for |101>, two iterations (success probability 0.945).
OPENQASM 3.0;
include "stdgates.inc";
qubit[3] q;
bit[3] c;
gate oracle a, b, t { ctrl @ negctrl @ z a, b, t; }  // phase flip of |101>: a = 1, b = 0, t = 1
gate diffusion a, b, t {
  h a; h b; h t;
  x a; x b; x t;
  ctrl(2) @ z a, b, t;
  x a; x b; x t;
  h a; h b; h t;
}
h q[0]; h q[1]; h q[2];
oracle q[0], q[1], q[2];
diffusion q[0], q[1], q[2];
oracle q[0], q[1], q[2];
diffusion q[0], q[1], q[2];
c = measure q;
