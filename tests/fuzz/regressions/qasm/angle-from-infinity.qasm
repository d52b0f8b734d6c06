include "stdgates.inc";
qubit[2] q;
bit[2] c;
int[8] i = 127;
i += 1;
uint[4] u = 15;
u = u + 1;
angle[4] a = 3 * pi / 0;
a = a + a;
rz(popcount(bit[8](0b1011)) + rotl(uint[4](0b1001), 1) + mod(-7, 3) + float(int[4](13))) q[0];
rz(a) q[1];
c = measure q;
if (c == 2) { x q[0]; } 
if (c[0]) x q[1]; else z q[1];
duration d = 100ns;
delay[d] q;
box [2us] { h q[0]; }
#pragma anything
@annotation
cal { whatever; }
