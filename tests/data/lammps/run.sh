#!/bin/sh
# Regenerate grains.dump and contacts.dump (needs the Debian package `lammps`).
set -e
cd "$(dirname "$0")"
rm -f grains.dump contacts.dump
lmp -in deposit2d.in -log log.lammps -screen none
echo "wrote $(pwd)/grains.dump and contacts.dump"
