% Writes dspace_chirp_synthetic.mat, the MTS DAQ export mts_daq_chirp_synthetic.txt in the
% dSPACE ControlDesk recorder's layout (datasets/SOURCES.md): the same samples, in
% engineering units. Run from this folder: octave-cli make_dspace_chirp.m
text = fileread("mts_daq_chirp_synthetic.txt");
% rows: sample number, date-time, CHANNEL0, CHANNEL1, CHANNEL2[, events]
t = regexp(text, '^\s*\d+,[^,]*,\s*([-0-9.]+),\s*([-0-9.]+),\s*([-0-9.]+)', "tokens", "lineanchors");
volts = str2double(vertcat(t{:}));       % CHANNEL0, CHANNEL1, CHANNEL2
n = rows(volts);
run.X.Name = "Time";
run.X.Data = (0:n - 1) * 0.001;           % the export's Sampling Interval
names = {"x_meas", "F_spec", "x_cmd"};
paths = {"Model Root/Table/Displacement [mm]", "Model Root/Specimen/Force [N]", "Model Root/Controller/Command [mm]"};
scale = [10.0, 9806.65, 10.0];            % mm/V, N/V, mm/V
for i = 1:3
  run.Y(i).Name = names{i};
  run.Y(i).Path = paths{i};
  run.Y(i).Data = volts(:, i)' * scale(i);
end
run.Description = "synthetic chirp, 0.5-20 Hz, 20 s at 1 kHz (from mts_daq_chirp_synthetic.txt)";
chirp_run_001 = run;
save("-v7", "dspace_chirp_synthetic.mat", "chirp_run_001");
printf("dspace_chirp_synthetic.mat: %d samples of %d channels\n", n, numel(run.Y));
