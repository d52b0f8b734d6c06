
qreg q_00¾relet;
