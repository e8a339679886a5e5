#!/bin/sh
# Regenerate the committed LAMMPS runs (needs the Debian package `lammps`, binary lmp).
#   bash run.sh              all of them
#   bash run.sh friction2d   one of: frictionless (deposit2d.in here), friction2d, friction3d,
#                            isostatic2d, walldump2d, shear2d
# friction2d/, friction3d/, isostatic2d/ and walldump2d/ hold an input script (in.deposit), its log.lammps and the final
# state as gzip-compressed dumps (gzip -n: the bytes depend only on the content); shear2d/ a
# slowly compressed packing dumped every 4000 steps (26 frames, in.compress).
set -e
cd "$(dirname "$0")"
targets=${*:-"frictionless friction2d friction3d isostatic2d walldump2d shear2d"}
for t in $targets; do
  case $t in
    frictionless)
      rm -f grains.dump contacts.dump
      lmp -in deposit2d.in -log log.lammps -screen none
      echo "wrote $(pwd)/grains.dump and contacts.dump" ;;
    friction2d|friction3d|isostatic2d)
      (cd "$t" && rm -f grains.dump* contacts.dump* &&
       lmp -in in.deposit -log log.lammps -screen none &&
       gzip -n -9 grains.dump contacts.dump)
      echo "wrote $(pwd)/$t/grains.dump.gz and contacts.dump.gz" ;;
    walldump2d)
      (cd "$t" && rm -f ./*.dump* final.data* &&
       lmp -in in.deposit -log log.lammps -screen none &&
       gzip -n -9 grains.dump contacts.dump wallcontacts.dump final.data)
      echo "wrote $(pwd)/$t/*.dump.gz and final.data.gz" ;;
    shear2d)
      (cd "$t" && rm -f ./*.dump* final.data* &&
       lmp -in in.compress -log log.lammps -screen none &&
       gzip -n -9 grains.dump contacts.dump final.data)
      echo "wrote $(pwd)/$t/*.dump.gz and final.data.gz" ;;
    *) echo "unknown run $t" >&2; exit 2 ;;
  esac
done
