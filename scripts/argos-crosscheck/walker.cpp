/*
 * The straight walker of fcmsim's `no_knowledge` graph (graphs/semantic_search.fcm) as an
 * ARGoS 3 controller, and loop functions that measure it as fcmsim's examples/walker.rs does.
 * Built against an ARGoS 3.0.0-beta56 build tree by run.sh; not part of fcmsim's build.
 *
 * Controller (label "fcmsim_walker"): left_front = max(ps0, ps1), right_front = max(ps6, ps7);
 * cornered when min(left_front, right_front) >= 0.3, then wheels (0, 0.2) m/s; otherwise
 * (0.2 - 0.5 right_front, 0.2 - 0.5 left_front) m/s, clamped to +-0.2. ARGoS's built-in
 * e-puck has its rays at fcmsim's angles (17, 50, 90, 150, -150, -90, -50, -17 degrees) and
 * fcmsim's IR response.
 *
 * Loop functions (label "fcmsim_walker_loop"), <params mode="rooms|wall" .../>:
 *   rooms: rooms="x0 y0 x1 y1; ..." target="x y r": prints at the end
 *          "rooms changes=N found_tick=T" (T -1 when never on the target), room of the
 *          centre as fcmsim's metrics, found when a ground sensor is on the target disk.
 *   wall:  the wall is y = 0 (its face); prints "wall exit_deg=A standoff_mm=S ticks=K" once
 *          the robot is 0.3 m clear of it after coming within 0.1 m, and ends the run.
 */
#include <argos3/core/control_interface/ci_controller.h>
#include <argos3/core/simulator/loop_functions.h>
#include <argos3/core/simulator/entity/embodied_entity.h>
#include <argos3/plugins/robots/e-puck/control_interface/ci_epuck_proximity_sensor.h>
#include <argos3/plugins/robots/e-puck/simulator/epuck_entity.h>
#include <argos3/plugins/robots/generic/control_interface/ci_differential_steering_actuator.h>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <sstream>
#include <vector>

using namespace argos;

class CFcmsimWalker : public CCI_Controller {
public:
   void Init(TConfigurationNode&) override {
      m_pcWheels = GetActuator<CCI_DifferentialSteeringActuator>("differential_steering");
      m_pcProximity = GetSensor<CCI_EPuckProximitySensor>("epuck_proximity");
   }
   void ControlStep() override {
      const CCI_EPuckProximitySensor::TReadings& p = m_pcProximity->GetReadings();
      Real lf = std::max(p[0].Value, p[1].Value);
      Real rf = std::max(p[6].Value, p[7].Value);
      Real l, r;
      if(std::min(lf, rf) >= 0.3) {
         l = 0.0; r = 0.2;
      } else {
         l = 0.2 - 0.5 * rf;
         r = 0.2 - 0.5 * lf;
      }
      l = std::max(-0.2, std::min(0.2, l));
      r = std::max(-0.2, std::min(0.2, r));
      /* The actuator takes cm/s. */
      m_pcWheels->SetLinearVelocity(100.0 * l, 100.0 * r);
   }
private:
   CCI_DifferentialSteeringActuator* m_pcWheels = nullptr;
   CCI_EPuckProximitySensor* m_pcProximity = nullptr;
};

REGISTER_CONTROLLER(CFcmsimWalker, "fcmsim_walker")

struct SRect { Real x0, y0, x1, y1; };

class CFcmsimWalkerLoop : public CLoopFunctions {
public:
   void Init(TConfigurationNode& t_tree) override {
      TConfigurationNode& tParams = GetNode(t_tree, "params");
      GetNodeAttribute(tParams, "mode", m_strMode);
      if(m_strMode == "rooms") {
         std::string strRooms, strTarget;
         GetNodeAttribute(tParams, "rooms", strRooms);
         GetNodeAttribute(tParams, "target", strTarget);
         std::stringstream ss(strRooms);
         std::string item;
         while(std::getline(ss, item, ';')) {
            std::stringstream is(item);
            SRect r;
            if(is >> r.x0 >> r.y0 >> r.x1 >> r.y1) m_vecRooms.push_back(r);
         }
         std::stringstream ts(strTarget);
         ts >> m_fTx >> m_fTy >> m_fTr;
      }
      CSpace::TMapPerType& m = GetSpace().GetEntitiesByType("e-puck");
      m_pcRobot = any_cast<CEPuckEntity*>(m.begin()->second);
   }
   void PreStep() override {
      /* The pose the robot senses at this tick, as fcmsim records its metrics. */
      const SAnchor& a = m_pcRobot->GetEmbodiedEntity().GetOriginAnchor();
      Real x = a.Position.GetX(), y = a.Position.GetY();
      CRadians z, yy, xx;
      a.Orientation.ToEulerAngles(z, yy, xx);
      Real th = z.GetValue();
      UInt32 tick = GetSpace().GetSimulationClock();
      if(m_strMode == "rooms") {
         int room = -1;
         for(size_t i = 0; i < m_vecRooms.size(); ++i) {
            const SRect& r = m_vecRooms[i];
            if(x >= r.x0 && x <= r.x1 && y >= r.y0 && y <= r.y1) { room = (int)i; break; }
         }
         if(room >= 0 && room != m_nRoom) {
            if(m_nRoom >= 0) ++m_unChanges;
            m_nRoom = room;
         }
         if(m_nFound < 0) {
            const Real g[3][2] = {{0.03, -0.009}, {0.03, 0.0}, {0.03, 0.009}};
            for(auto& o : g) {
               Real gx = x + o[0] * std::cos(th) - o[1] * std::sin(th) - m_fTx;
               Real gy = y + o[0] * std::sin(th) + o[1] * std::cos(th) - m_fTy;
               if(gx * gx + gy * gy <= m_fTr * m_fTr) { m_nFound = (int)tick; break; }
            }
         }
      } else {
         Real gap = y - 0.035;
         m_fStandoff = std::min(m_fStandoff, gap);
         if(gap < 0.1) m_bNear = true;
         if(m_bNear && gap > 0.3 && !m_bDone) {
            m_bDone = true;
            std::cout << "wall exit_deg=" << std::atan2(std::sin(th), std::fabs(std::cos(th))) * 180.0 / M_PI
                      << " standoff_mm=" << m_fStandoff * 1000.0 << " ticks=" << tick << std::endl;
         }
      }
   }
   bool IsExperimentFinished() override { return m_bDone; }
   void PostExperiment() override {
      if(m_strMode == "rooms") {
         std::cout << "rooms changes=" << m_unChanges << " found_tick=" << m_nFound << std::endl;
      } else if(!m_bDone) {
         std::cout << "wall none" << std::endl;
      }
   }
private:
   std::string m_strMode;
   std::vector<SRect> m_vecRooms;
   Real m_fTx = 0, m_fTy = 0, m_fTr = 0;
   CEPuckEntity* m_pcRobot = nullptr;
   int m_nRoom = -1, m_nFound = -1;
   UInt32 m_unChanges = 0;
   Real m_fStandoff = 1e9;
   bool m_bNear = false, m_bDone = false;
};

REGISTER_LOOP_FUNCTIONS(CFcmsimWalkerLoop, "fcmsim_walker_loop")
