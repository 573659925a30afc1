"""Warm numba's cache of the simulator: compile its kernels once (open and closed loop), so a student's
first simulation does not wait for the compiler. Run by binder/postBuild, as the user who owns the
repository (numba keeps the cache beside the package only where that user can write; docs/teaching.md)."""
from pendcon_course.designs import h2
from pendcon_course.evaluation import evaluation_plants
from pendcon_course.simulate import simulate

plants = evaluation_plants()
simulate(plants["nominal"], u=[0.0] * 10, sample_time=1e-3)
simulate(plants["extended"], controller=h2().K, t_final=0.01)
print("numba cache warmed")
