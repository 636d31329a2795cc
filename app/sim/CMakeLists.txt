# kestrel-sim: the application on HAL fakes in virtual time.
# Foundation stage: the executive with placeholder tasks; the closed-loop simulation issue
# replaces the placeholders with the real pipeline.
kestrel_add_firmware(kestrel-sim SOURCES main_sim.cpp DEPS kestrel_rt_executive)
