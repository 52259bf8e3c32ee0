# Plots of a CLI run's timeseries.csv (columns: step, t, dt, sweeps, error, restarts,
# ke_translational, ke_rotational, ...): timestep.png, dt against t on a log scale like the
# paper's Fig. 13, and energy.png, the kinetic energies against t.
# Variables: infile, outdir, label. Usage: gnuplot -e "infile='..'; outdir='..'; label='..'" this
set terminal pngcairo size 900,500 font "sans,12"
set datafile separator ","
set grid
set xlabel "t [s]"

set output outdir."/timestep.png"
set title sprintf("%s: time-step size", label)
set logscale y
set format y "%.0e"
set ylabel "dt [s]"
set key bottom right
plot infile every ::1 using 2:3 with lines lw 1.5 lc rgb "#1f4fd8" title "accepted dt (steps that land on an output time are shortened)"

set output outdir."/energy.png"
set title sprintf("%s: kinetic energy", label)
set ylabel "energy [J]"
set format y "%.0e"
set key top left
plot infile every ::1 using 2:($7 > 0 ? $7 : NaN) with lines lw 1.5 lc rgb "#d62020" title "translational", \
     infile every ::1 using 2:($8 > 0 ? $8 : NaN) with lines lw 1.5 lc rgb "#1f4fd8" title "rotational"
