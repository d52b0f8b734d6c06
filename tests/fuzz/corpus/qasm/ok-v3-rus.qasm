include "stdgates.inc";
qubit a;
qubit w;
bit ok = 1;
bit[4] tries;
uint n = 0;
while (ok == 1 && n < 15) {
  reset a;
  reset w;
  h a;
  cx a, w;
  ok = measure a;
  n += 1;
}
tries = n;
