# vsgrasp-campaign: the campaign logic as a library (tested without processes),
# the CLI that runs vsgrasp-episode per trial, and the plot script (Python,
# matplotlib, like vsgrasp-plot) behind a bin/ wrapper.
vsgrasp_library(vsgrasp_campaign campaign.cc)
target_link_libraries(vsgrasp_campaign PUBLIC nlohmann_json::nlohmann_json)

add_executable(vsgrasp-campaign campaign_main.cc)
target_link_libraries(vsgrasp-campaign PRIVATE vsgrasp_campaign vsgrasp_io vsgrasp_runtime)
# It runs these (found next to itself in bin/).
add_dependencies(vsgrasp-campaign vsgrasp-episode vsgrasp-launch vsgrasp-sim vsgrasp-perception
  vsgrasp-controller)

vsgrasp_script(vsgrasp-campaign-plot vsgrasp-campaign-plot.in)
