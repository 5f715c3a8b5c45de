# Thesis Ch. 4 / Sec. 5.4: free-free modal analysis of one homogeneous soil layer block.


rule layer_eigen:
    """Free-free modes (f <= f_max, six rigid modes included) of one layer by the
    4th-order staggered finite differences, enriched when the spec says so. The file
    name carries geometry, mesh, material and band (railvib.naming), so studies share
    it; the spec's numbers come from the config (layer_spec), not from the name."""
    output:
        "results/layers/{layer}.h5",
    log:
        "logs/layer_eigen/{layer}.log",
    params:
        section=section_layer_eigen,
        expect=expected_inputs,
        spec=lambda wc: layer_spec(wc.layer).as_dict(),
        solver=solver_options(),
        code=STAGE_CODE["layer_eigen"],
    threads: stage_threads("layer_eigen")
    resources:
        **stage_resources("layer_eigen"),
    conda:
        "../envs/railvib.yaml"
    script:
        "../scripts/layer_eigen.py"
