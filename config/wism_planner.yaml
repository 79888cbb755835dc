# Defaults of every wism_planner parameter (`ros2 param describe /wism_planner <name>`).
/**/wism_planner:   # any namespace (launch argument namespace:=...)
  ros__parameters:
    time_limit: 5.0            # s, total budget from receipt of the targets to the path
    turning_radius: 1.0        # m, minimum turning radius of the vehicle
    path_resolution: 0.1       # m, spacing of the poses of the published path
    max_path_poses: 100000     # most poses in the path; a longer tour is sampled coarser
    frame_id: map              # frame of the outputs when the input header has none
    cost_rate: 10.0            # Hz, most best_cost / best_estimate messages per second
    method: awism-ea           # awism-ea, wism-ea, iwism-ea, mwism-ea, wiris-ea, iris-ea,
                               # baseline, aa, sa
    seed: -1                   # -1: a fresh random seed per run
    model_path: ''             # surrogate model (.npz); empty: the shipped model (read-only)
    use_start: false           # plan from the latest pose on start / odom (waits for one)
    end: closed                # closed (back to the start pose), open, pose (latest end_pose)
    use_target_headings: false # PoseArray orientations are the targets' headings
    heading_tolerance: 0.0     # rad, allowed deviation from them (pi or more: free)
    warm_start: true           # plan a set sharing targets with the last tour from that tour
    bound_time: 0.0            # s proving a lower bound on every tour after a plan; 0: off
    population_size: 100       # EA population size N (paper)
    tournament_size: 3         # EA tournament size t (paper), <= population_size
    mutation_probability: 0.8  # EA mutation probability p_m (paper)
    elite_size: 20             # EA elite size e (paper), < population_size
    k_max: 1024                # finest heading resolution of the final IRIS (paper)
    gap_tolerance: 0.001       # the final IRIS stops at this relative gap
    cache_size: 1048576        # window costs the surrogate caches
    fitness_k_max: 16          # IRIS k_max of the exact fitnesses (wiris-ea, iris-ea)
    fitness_threads: 2         # threads sharing those fitnesses per generation
    local_search_share: 0.75   # awism-ea: share of the search for true-length local search
    threads: 1                 # awism-ea: 2 runs that local search beside the EA as well
    samples: 8                 # headings per target of method sa
    stall_time: 0.0            # s without a shorter tour that ends the search; 0: off
