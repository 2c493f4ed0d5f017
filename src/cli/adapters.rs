//! `whitted adapters`: every adapter wgpu finds, on every API (or those `--api` names).

use anyhow::Result;
use clap::Args;

#[derive(Args)]
pub(crate) struct AdaptersArgs {
    /// Print them as a JSON array instead of a line each.
    #[arg(long)]
    json: bool,
    /// Only the adapters of these APIs: vulkan, gl, metal, dx12 (several with commas).
    /// Default: WGPU_BACKEND, else every API.
    #[arg(long, value_name = "API", value_parser = super::parse_api)]
    api: Option<(wgpu::Backends, String)>,
}

/// `whitted adapters`.
pub(crate) fn adapters(args: AdaptersArgs) -> Result<()> {
    let choice = whitted::gpu::AdapterChoice {
        adapter: None,
        api: args.api.clone(),
    };
    let list = whitted::gpu::list_adapters(&choice);
    if let Some((_, words)) = &args.api
        && list.is_empty()
    {
        anyhow::bail!("--api {words}: no adapter found on that API");
    }
    if args.json {
        let v: Vec<serde_json::Value> = list
            .iter()
            .map(|e| {
                let i = &e.info;
                serde_json::json!({
                    "index": e.index,
                    "name": i.name,
                    "api": whitted::gpu::api_name(i.backend),
                    "device_type": whitted::gpu::device_type_name(i.device_type),
                    "driver": i.driver,
                    "driver_info": i.driver_info,
                    "vendor": i.vendor,
                    "device": i.device,
                    "ray_queries": e.ray_queries,
                    "subgroup_min_size": i.subgroup_min_size,
                    "subgroup_max_size": i.subgroup_max_size,
                })
            })
            .collect();
        say!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
        return Ok(());
    }
    if list.is_empty() {
        say!(
            "no adapter found (install a Vulkan driver: on Debian/Ubuntu without a GPU, \
             `apt-get install mesa-vulkan-drivers`)"
        );
        return Ok(());
    }
    for e in &list {
        let i = &e.info;
        say!(
            "{}  driver {} ({}), ray queries {}, subgroup size {}..{}",
            whitted::gpu::brief(e),
            if i.driver.is_empty() { "?" } else { &i.driver },
            i.driver_info,
            if e.ray_queries { "yes" } else { "no" },
            i.subgroup_min_size,
            i.subgroup_max_size
        );
    }
    Ok(())
}
