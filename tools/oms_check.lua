-- OMSimulator (Lua) checks of flexbeam's FMUs, run by tools/build_fmu_hosts.sh (RUN=1) in a
-- folder holding fw2.fmu, fw3.fmu, conv2.fmu, hale3.fmu (flying wing FMI 2.0/3.0, conventional
-- aircraft, clamped HALE wing).  Prints what each call returns (0 = oms_status_ok).
oms_setCommandLineOption("--suppressPath=true")
oms_setTempDirectory("./oms_tmp")

-- 1. four FMUs (three models, both FMI versions) and a second instance of one, in one system;
--    an input set between steps; FMU state get/set (rollback); reset and a second run
oms_newModel("m")
oms_addSystem("m.root", oms_system_wc)
oms_addSubModel("m.root.fw", "fw2.fmu")
oms_addSubModel("m.root.fw3", "fw3.fmu")
oms_addSubModel("m.root.fwb", "fw2.fmu")
oms_addSubModel("m.root.conv", "conv2.fmu")
oms_addSubModel("m.root.hale", "hale3.fmu")
oms_setResultFile("m", "")
oms_setStopTime("m", 3.0)
oms_setFixedStepSize("m.root", 0.01)
print("instantiate", oms_instantiate("m"))
print("initialize", oms_initialize("m"))
print("stepUntil 1", oms_stepUntil("m", 1.0))
print("set flap", oms_setReal("m.root.fw.flap_rad", -0.05), oms_setReal("m.root.fw3.flap_rad", -0.05))
print("getState", oms_getState("m.root.fw"), oms_getState("m.root.fw3"))
print("stepUntil 2", oms_stepUntil("m", 2.0))
local p2, p3, pb = oms_getReal("m.root.fw.pitch_rad"), oms_getReal("m.root.fw3.pitch_rad"), oms_getReal("m.root.fwb.pitch_rad")
print(string.format("pitch_rad at 2 s: FMI 2.0 %.17g, FMI 3.0 %.17g, other instance (trim flap) %.17g", p2, p3, pb))
print("setState", oms_setState("m.root.fw"), oms_setState("m.root.fw3"))
print(string.format("north_m after setState (back at 1 s): %.17g", oms_getReal("m.root.fw.north_m")))
print("freeState", oms_freeState("m.root.fw"), oms_freeState("m.root.fw3"))
print("reset", oms_reset("m"))
print("initialize", oms_initialize("m"))
print("stepUntil 2", oms_stepUntil("m", 2.0))
print(string.format("pitch_rad at 2 s after reset: %.17g, other instance %.17g",
                    oms_getReal("m.root.fw.pitch_rad"), oms_getReal("m.root.fwb.pitch_rad")))
print("terminate", oms_terminate("m"))
print("delete", oms_delete("m"))

-- 2. an output of each FMU fed into an input of the other (roll -> flap): an algebraic loop
--    only if the outputs declared a direct dependence on the inputs
oms_newModel("loop")
oms_addSystem("loop.root", oms_system_wc)
oms_addSubModel("loop.root.a", "fw2.fmu")
oms_addSubModel("loop.root.b", "fw3.fmu")
oms_addConnection("loop.root.a.roll_rad", "loop.root.b.flap_rad")
oms_addConnection("loop.root.b.roll_rad", "loop.root.a.flap_rad")
oms_setResultFile("loop", "")
oms_setStopTime("loop", 1.0)
oms_setFixedStepSize("loop.root", 0.01)
print("instantiate", oms_instantiate("loop"))
print("initialize", oms_initialize("loop"))
print("simulate", oms_simulate("loop"))
print(string.format("pitch_rad at 1 s: a %.17g, b %.17g", oms_getReal("loop.root.a.pitch_rad"), oms_getReal("loop.root.b.pitch_rad")))
print("terminate", oms_terminate("loop"))
print("delete", oms_delete("loop"))
