OPENQASM 3;
include "stdgates.inc";
qubit a;
qubit w;
bit[3] c;
x w;
float fb = 0;
for int k in [2:-1:0] {
  reset a;
  h a;
  ctrl @ pow(2 ** k) @ p(2 * pi * 3 / 8) a, w;
  p(-fb) a;
  h a;
  c[2 - k] = measure a;
  fb = fb / 2;
  if (c[2 - k]) { fb += pi / 2; }
}
