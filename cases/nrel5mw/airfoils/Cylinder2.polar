# NREL 5-MW airfoil Cylinder2: Cl, Cd, Cm table and AeroDyn UA inputs alpha0, T_f0 carried over from
# the OpenFAST deck file Airfoils/Cylinder2.dat (ROSCO example NREL-5MW, values of Jonkman et al. 2009,
# NREL/TP-500-38060; DOWEC data corrected for rotational stall delay by J. Jonkman).
# Converted by `cargo run -p fwt-aero --example convert_nrel5mw_deck`. The lift slope is derived
# from the table by fwt-aero (as AeroDyn does when C_lalpha is not given).
name = Cylinder2
stall_model = false
alpha_deg cl cd cm
-180 0 0.35 0
0 0 0.35 0
180 0 0.35 0
