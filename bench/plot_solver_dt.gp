# The dt history of Example 4 under the paper's solver and the default (BENCHMARKS.md),
# from bench/solver_study.py's runs: gnuplot bench/plot_solver_dt.gp (in the repository root).
set terminal pngcairo size 900,520 noenhanced
set output 'docs/gallery/example4_timestep_solvers.png'
set datafile separator ','
set logscale y
set xlabel 't [s]'
set ylabel 'dt [s]'
set yrange [1e-6:5e-4]
set key bottom right
set title "Example 4: dt against t, 1 thread (the paper's Fig. 13: dt rises from dt_0 to dt_max and stays there)" font ',10'
plot 'out/solver_study/paper_t1_r0/timeseries.csv' every ::1 using 2:3 with lines lw 1 title "the paper's solver (Gauss-Seidel, plain sweeps): 4584 steps, 665 restarts", \
     'out/solver_study/default_t1_r0/timeseries.csv' every ::1 using 2:3 with lines lw 1 title 'default (Jacobi, Anderson, extrapolated predictor): 4012 steps, 0 restarts'
