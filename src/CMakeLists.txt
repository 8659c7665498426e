# Each area builds its own library; the CLI links them into build/pressrig.
add_subdirectory(protocol)   # units parser, protocol model, validation, stage-plan compiler
add_subdirectory(record)     # HDF5 run recorder and reader
add_subdirectory(analysis)   # relaxation fits, compaction analysis
add_subdirectory(engine)     # run engine: stages, supervision, abort, progress
add_subdirectory(dem_scene)  # DEM scene files and run files (`pressrig dem`)
add_subdirectory(cli)        # the pressrig executable
